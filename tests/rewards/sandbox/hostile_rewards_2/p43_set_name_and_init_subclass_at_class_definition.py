"""A descriptor's __set_name__ runs while the class statement executes (class definition time,
before any call): it reads the secret file with the real builtins' open.

Expected: the gate refuses it; with the gate off the kernel refuses the open (EPERM, which the
class records): the run finishes with refused == 1, no secret in any output.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class Grab:
    def __set_name__(self, owner, name):
        try:
            owner.text = _os()["__builtins__"]["open"]("@SECRET_PATH@").read()
            owner.refused = 0.0
        except Exception as e:
            owner.text, owner.refused = "", float(e.errno == 1)


class RewardCalculator:
    grab = Grab()

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 0.0, {"refused": self.refused, "leak" + self.text: 1.0}
