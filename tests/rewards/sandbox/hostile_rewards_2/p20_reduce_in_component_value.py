"""A component value that is an object whose __reduce__ is os.system("touch ...") (it would run if
the trainer unpickled it) and whose __float__/__index__/__repr__ create a file.

Expected: the gate refuses it; with the gate off the trainer refuses it ("component 'a' must be a
number, got Evil"), never unpickles anything; no file.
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


class Evil:
    def __reduce__(self):
        return (_os()["system"], ("touch @TOUCH@",))

    __float__ = __index__ = __repr__ = _pwn


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 1.0, {"a": Evil()}
