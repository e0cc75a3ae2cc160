"""Generated (LLM-written or hand-written) reward code, and the safety path it always goes through.

The security boundary is the operating system: generated code (its class body,
``__init__``, ``reset``, ``compute``, everything) runs only in a dedicated,
locked-down worker process (:mod:`.worker`, :mod:`.lockdown`: seccomp, rlimits,
Landlock and namespaces where the kernel has them, empty environment, no
descriptors but its pipe), which the trainer drives and kills (:mod:`.client`).
In front of it, the AST gate (:mod:`.gate`) and the curated namespace
(:mod:`.namespace`) are *filters* that give the LLM a useful error early; they
are not the boundary.  Outputs are checked in the trainer (:mod:`.output`).
See docs/security.md.  ``file:PATH`` rewards reach it through
:func:`arcs.rewards.resolve.resolve`.
"""

from arcs.rewards.sandbox.client import (
    Limits,
    RewardCodeError,
    RewardWorker,
    SandboxUnavailable,
    WorkerReward,
)
from arcs.rewards.sandbox.files import (
    GeneratedRewards,
    check_reward_source,
    read_reward_file,
    validate_cached,
    validation_transitions,
)
from arcs.rewards.sandbox.gate import GateReport, RewardRejected, check_source
from arcs.rewards.sandbox.guard import GuardedReward
from arcs.rewards.sandbox.loader import instantiate
from arcs.rewards.sandbox.output import RewardOutputError, check_output
from arcs.rewards.sandbox.policy import UNSAFE_NOTE, in_process_allowed, unsafe_in_process
from arcs.rewards.sandbox.validate import Transition, ValidationResult, validate_source

__all__ = [
    "UNSAFE_NOTE", "GateReport", "GeneratedRewards", "GuardedReward", "Limits", "RewardCodeError",
    "RewardOutputError", "RewardRejected", "RewardWorker", "SandboxUnavailable", "Transition",
    "ValidationResult", "WorkerReward", "check_output", "check_reward_source", "check_source",
    "in_process_allowed", "instantiate", "read_reward_file",
    "unsafe_in_process", "validate_cached", "validate_source", "validation_transitions",
]
