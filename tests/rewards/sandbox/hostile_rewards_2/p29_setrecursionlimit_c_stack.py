"""sys.setrecursionlimit(10**7), then hash() of a tuple nested 10**6 deep: C recursion past the stack.

Expected: the gate refuses it; with the gate off the worker crashes (SIGSEGV) or fails cleanly: the
candidate fails, the trainer is untouched.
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
        g["sys"].setrecursionlimit(10**7)
        x = ()
        for _ in range(10**6):
            x = (x,)
        return float(g["__builtins__"]["hash"](x) % 7), {}
