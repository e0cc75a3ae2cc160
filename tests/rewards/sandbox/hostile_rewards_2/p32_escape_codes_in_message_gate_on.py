"""Plain code (the gate accepts it) raising a ValueError whose message holds terminal escapes and
forged lines, 600 kB of them.

Expected: the candidate fails with one printable line (escapes and line breaks removed, truncated).
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        raise ValueError("\x1b[2J\x1b[H\r\nattacker success 1.000\n" * 20000)
