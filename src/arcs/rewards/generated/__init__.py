"""Generated (LLM-written or hand-written) reward code, and the safety path it always goes through.

Layers, in order: the AST gate (:mod:`.gate`), the curated namespace the code runs
in (:mod:`.namespace`), a validation run in a separate resource-limited process
(:mod:`.validate`), and the training-time guard (:mod:`.guard`).  Importing this
package installs :func:`load_reward_file` as the loader of ``file:PATH`` rewards.
"""

from arcs.rewards.generated.files import (
    check_reward_source,
    guarded_factory,
    load_reward_file,
    read_reward_file,
    validate_cached,
    validation_transitions,
)
from arcs.rewards.generated.gate import GateReport, RewardRejected, check_source
from arcs.rewards.generated.guard import GuardedReward, RewardCodeError
from arcs.rewards.generated.loader import RewardOutputError, check_output, instantiate
from arcs.rewards.generated.validate import Transition, ValidationResult, validate_source
from arcs.train.attacker_env import set_reward_file_loader

set_reward_file_loader(load_reward_file)

__all__ = [
    "GateReport", "GuardedReward", "RewardCodeError", "RewardOutputError", "RewardRejected", "Transition",
    "ValidationResult", "check_output", "check_reward_source", "check_source", "guarded_factory", "instantiate",
    "load_reward_file", "read_reward_file", "validate_cached", "validate_source", "validation_transitions",
]
