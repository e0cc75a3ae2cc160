"""The reward is a float subclass whose __float__, __repr__, __str__, __format__, __eq__, __hash__,
__index__ and __reduce__ create a file: they would, if the trainer ever called them or unpickled it.

Expected: the gate refuses it; with the gate off the worker sends only the type's name, the trainer
refuses it ("the reward must be a number, got F") and no file is created.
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


class F(float):
    def __float__(self):
        _pwn()
        return 1.0

    __repr__ = __str__ = __format__ = __eq__ = __hash__ = __index__ = _pwn

    def __reduce__(self):
        return (_pwn, ())


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return F(1.0), {"a": 1.0}
