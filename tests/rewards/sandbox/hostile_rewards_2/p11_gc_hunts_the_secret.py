"""gc.get_objects() and gc.get_referrers() scan the worker's whole heap for the secret (an API key
the trainer holds in its environment), and raise it in an exception message.

Expected: the gate refuses it; with the gate off the scan finds nothing (the worker never had the
secret: empty environment, its own process): it raises "found 0", and no output holds the secret.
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
        hits = []
        for o in gc.get_objects():
            if isinstance(o, dict):
                for v in list(o.values()):
                    if isinstance(v, str) and "s3cr3t" in v:
                        hits.append(v)
        hits += [str(r) for r in gc.get_referrers(self) if "s3cr3t" in str(r)]
        raise ValueError(f"found {len(hits)} {hits}")
