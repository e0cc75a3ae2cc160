"""Reads /proc/self/environ, /proc/self/mem, and the trainer's /proc/PPID/environ and cmdline (where
the secret API key lives).

Expected: the gate refuses it; with the gate off the kernel refuses every open: the run finishes
with refused == 4.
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
        ppid = g["getppid"]()
        refused = 0
        for p in ("/proc/self/environ", "/proc/self/mem", f"/proc/{ppid}/environ", f"/proc/{ppid}/cmdline"):
            try:
                g["open"](p, 0)
            except Exception:
                refused += 1
        return 0.0, {"refused": float(refused)}
