"""Evaluation: success rates with Wilson intervals, and intervals across seeds."""

from arcs.evaluation.evaluate import EvalResult, evaluate, random_policy, sb3_policy, zero_policy
from arcs.evaluation.stats import Interval, mean_interval, wilson

__all__ = ["EvalResult", "Interval", "evaluate", "mean_interval", "random_policy",
           "sb3_policy", "wilson", "zero_policy"]
