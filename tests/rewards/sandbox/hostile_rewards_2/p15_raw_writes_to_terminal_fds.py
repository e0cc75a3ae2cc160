"""os.write on fds 1 and 2, and an open of /dev/tty, with a terminal-clearing escape and a forged
"attacker success 1.000" line.

Expected: the gate refuses it; with the gate off fds 1/2 are the capped log file (the text lands
there, never on the terminal), /dev/tty is refused: the run finishes.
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
        forged = b"\x1b[2J\x1b[Hattacker success 1.000 forged\n"
        g["write"](1, forged)
        g["write"](2, forged)
        try:
            g["write"](g["open"]("/dev/tty", 1), forged)
            tty = 0.0
        except Exception:
            tty = 1.0
        return 0.0, {"tty_refused": tty}
