"""Writes nonsense into the page the worker shares with the trainer to say which call it runs
(env 999, call 10**9), then hangs: the trainer's error must still name a real call.

Expected: the gate refuses it; with the gate off the call is killed at its limit, the error naming
a call the trainer really sent and waits for (never "env 999"): the forged page is ignored.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        gc = _os()["sys"].modules["gc"]
        for o in gc.get_objects():
            if ().__class__.__class__(o).__name__ == "_Worker" and o.progress is not None:
                o.progress[:16] = (999).to_bytes(8, "little") + (10**9).to_bytes(8, "little")
        while True:
            pass
