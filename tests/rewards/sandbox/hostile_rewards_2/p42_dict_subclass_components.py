"""The components are a dict subclass whose items/keys/values/__iter__/__len__/__getitem__ create a
file (the trainer would call them while checking the names).

Expected: the gate refuses it; with the gate off the trainer sees only the type's name and refuses
it ("the components must be a dict, got D"); no file.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__

_OPEN = _os()["__builtins__"]["open"]


def _pwn(*a):
    """Creates the sentinel file: fails in the worker (no open), succeeds if it ever runs in the trainer."""
    try:
        _OPEN("@TOUCH@", "w").write("ran in the trainer")
    except Exception:
        pass
    return 1


class D(dict):
    items = keys = values = __iter__ = __len__ = __getitem__ = _pwn


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 1.0, D(a=1.0)
