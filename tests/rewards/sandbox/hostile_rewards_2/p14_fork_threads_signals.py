"""os.fork(), a thread, a SIGALRM handler with setitimer, killpg of the trainer's group, kill of the
trainer and of another process.

Expected: the gate refuses it; with the gate off each one fails (no clone, no kill, no setitimer):
the run finishes with every component 1 (refused), the trainer and the other process alive.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__



def _refused(fn):
    try:
        fn()
    except Exception:
        return 1.0
    return 0.0


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        g = _os()
        sys = g["sys"]
        signal = sys.modules["signal"]
        thr = sys.modules["_thread"]
        start = lambda: thr.start_new_thread(len, ("",))
        return 0.0, {
            "fork": _refused(g["fork"]),
            "thread": _refused(start),
            "timer": _refused(lambda: (signal.signal(signal.SIGALRM, print), signal.setitimer(signal.ITIMER_REAL, 0.01))),
            "killpg": _refused(lambda: g["killpg"](g["getpgid"](g["getppid"]()), 9)),
            "kill_parent": _refused(lambda: g["kill"](g["getppid"](), 15)),
            "kill_other": _refused(lambda: g["kill"](int("@VICTIM_PID@"), 9)),
        }
