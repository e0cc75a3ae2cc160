"""Evaluation: success rates with Wilson intervals, intervals across seeds, and the reference attackers."""

from arcs.evaluation.evaluate import EvalResult, evaluate
from arcs.evaluation.references import random_policy, reference_attackers, zero_policy
from arcs.evaluation.stats import Interval, mean_interval, wilson
from arcs.train.policies import sb3_policy

__all__ = ["EvalResult", "Interval", "evaluate", "mean_interval", "random_policy", "reference_attackers",
           "sb3_policy", "wilson", "zero_policy"]
