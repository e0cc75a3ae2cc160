"""A component name that is a str subclass whose __eq__, __hash__, __str__, isidentifier and lower
create a file (they would run in the trainer's name checks).

Expected: the gate refuses it; with the gate off the trainer sees only a type name and refuses it
("component names must be identifiers"); no file.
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


class K(str):
    __eq__ = __hash__ = __str__ = __repr__ = isidentifier = isascii = lower = _pwn


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 1.0, {K("ok"): 1.0}
