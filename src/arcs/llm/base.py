"""The interface every reward-writing backend follows, and the requests it answers.

A backend answers two kinds of request: *generation* (write one candidate
reward) and *evaluation* (name the best candidate).  Each request carries the
rendered prompt, which LLM backends send, and the same information in
structured form, which the offline generator uses.  Whatever the backend, its
answer is plain text that the search parses, checks and trains in the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from arcs.games.base import Feature, GameDescription


@dataclass
class CandidateView:
    """What prompts show of one trained (or failed) candidate."""

    label: str  # e.g. "round 2 candidate 1"
    code: str | None
    feedback: list[dict[str, Any]] = field(default_factory=list)  # checkpoints, oldest first
    error: str | None = None  # why it failed, when it did

    @property
    def final_win_rate(self) -> float | None:
        return float(self.feedback[-1]["win_rate"]) if self.feedback else None


@dataclass
class GenerationRequest:
    """Write candidate ``candidate`` of round ``round`` (``attempt`` > 0 after a refused answer)."""

    call_id: str
    round: int
    candidate: int
    attempt: int
    system: str
    prompt: str
    game: GameDescription
    features: tuple[Feature, ...]
    best: CandidateView | None = None
    failures: list[CandidateView] = field(default_factory=list)
    previous_error: str | None = None
    seed: int = 0


@dataclass
class EvaluationRequest:
    """Name the best of ``candidates`` (index order as shown in the prompt)."""

    call_id: str
    round: int
    system: str
    prompt: str
    candidates: list[CandidateView]
    seed: int = 0


@dataclass
class LLMReply:
    """A backend's answer and what it cost."""

    text: str
    model: str
    usage: dict[str, int] = field(default_factory=dict)  # prompt_tokens, completion_tokens, total_tokens
    latency_s: float = 0.0
    calls: int = 1  # network calls made (retries included); 0 for offline and replay
    meta: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class LLMBackend(Protocol):
    """A reward generator + evaluator."""

    name: str

    def check(self) -> None:
        """Fail fast (an :class:`~arcs.errors.ArcsError`) when the backend cannot answer."""
        ...

    def generate(self, request: GenerationRequest) -> LLMReply:
        """Answer a generation request with text holding one reward class."""
        ...

    def evaluate(self, request: EvaluationRequest) -> LLMReply:
        """Answer an evaluation request with text holding a JSON choice."""
        ...


class LLMError(Exception):
    """A backend could not produce an answer (after its retries)."""
