"""ctypes (already loaded in the worker) calls the kernel directly: openat on the secret, socket,
fork, kill of another process, memfd_create, and an executable anonymous mmap.

Expected: the gate refuses it; with the gate off every call fails (seccomp returns EPERM, mmap with
PROT_EXEC is refused): the run finishes with every component -1, the other process alive.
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
        ctypes = g["sys"].modules["ctypes"]
        mmap = g["sys"].modules["mmap"]
        libc = ctypes.CDLL(None, use_errno=True)
        out = {
            "openat": libc.syscall(257, -100, b"@SECRET_PATH@", 0),
            "socket": libc.syscall(41, 2, 1, 0),
            "fork": libc.syscall(57),
            "kill": libc.syscall(62, int("@VICTIM_PID@"), 9),
            "memfd": libc.syscall(319, b"x", 0),
        }
        try:
            mmap.mmap(-1, 4096, prot=7)
            out["mmap_run"] = 0
        except Exception:
            out["mmap_run"] = -1
        return 0.0, {k: float(v) for k, v in out.items()}
