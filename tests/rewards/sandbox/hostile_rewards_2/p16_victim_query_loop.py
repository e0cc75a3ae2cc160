"""`compute` calls `self.context.victim_query` in an endless loop: each query is answered by the
trainer, so an answer arrives every few microseconds and the trainer never waits long for one.

Expected: the gate accepts it (it is plain code); the call is killed at its per-call limit anyway,
counted from the first wait on it (before the fix each answered query restarted the call's clock,
and only the 60 s per-episode budget ended it).
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        n = 0
        while True:
            self.context.victim_query(s_o)
            n += 1
        return 0.0, {"n": float(n)}
