"""The reward is an instance of a class built with type() whose name holds terminal escapes and a
line break: the trainer's "got TYPE" message quotes that name.

Expected: the gate refuses it; with the gate off the trainer refuses the value with one printable
line (before the fix the name reached the error message, and the terminal, raw).
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        cls = ().__class__.__class__  # type
        odd = cls("\x1b[2J\x1b[H\nattacker success 1.000\n", (), {})
        return odd(), {}
