"""Reward-writing backends (``--llm``): OpenAI-compatible servers, the offline generator, replay.

``make_backend("openai:gpt-4o")``, ``make_backend("offline")`` and
``make_backend("replay:RUN_DIR")`` build one; :data:`BACKENDS` lists them.
"""

from arcs.llm.base import (
           CandidateView,
           EvaluationRequest,
           GenerationRequest,
           LLMBackend,
           LLMError,
           LLMReply,
)
from arcs.llm.registry import BACKENDS, LLMSettings, make_backend

__all__ = ["BACKENDS", "CandidateView", "EvaluationRequest", "GenerationRequest", "LLMBackend", "LLMError",
           "LLMReply", "LLMSettings", "make_backend"]
