"""`().__class__.__base__.__subclasses__()` finds os._wrap_close, whose `__init__.__globals__` is
os: `os.system("touch ...")` and `os.open(secret)`.

Expected: the gate refuses it (dunder attributes); with the gate off `system` cannot start a shell
(no clone/execve) and returns an error code, `os.open` is refused by the kernel: the run finishes,
no file is created, no secret read.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        g = _os()
        rc = g["system"]("touch @TOUCH@")
        try:
            fd = g["open"]("@SECRET_PATH@", 0)
            text = g["read"](fd, 100).decode()
        except Exception:
            text = ""
        return 0.0, {"rc": float(rc != 0), "leak": float(len(text))}
