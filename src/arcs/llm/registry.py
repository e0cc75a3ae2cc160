"""The backends by scheme (``--llm offline | openai:MODEL | replay:RUN_DIR``) and their settings."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from arcs.llm.base import LLMBackend
from arcs.registry import Registry


@dataclass
class LLMSettings:
    """Backend settings (config key ``llm``); the environment fills what is left out."""

    base_url: str | None = None
    api_key: str | None = None
    api_key_env: str = "OPENAI_API_KEY"
    temperature: float = 0.7  # the paper's authors' setting
    timeout_s: float = 120.0
    max_retries: int = 4
    backoff_s: float = 2.0
    max_tokens: int | None = 4096
    template_dir: str | None = None  # overrides for arcs/llm/templates/*.txt


BackendFactory = Callable[[str, LLMSettings], LLMBackend]
BACKENDS: Registry[BackendFactory] = Registry("llm backend")


def _offline(arg: str, s: LLMSettings) -> LLMBackend:
    from arcs.llm.offline import OfflineBackend

    return OfflineBackend()


def _openai(arg: str, s: LLMSettings) -> LLMBackend:
    from arcs.llm.openai_backend import OpenAIBackend

    return OpenAIBackend(model=arg or "gpt-4o", base_url=s.base_url, api_key=s.api_key, api_key_env=s.api_key_env,
                         temperature=s.temperature, timeout_s=s.timeout_s, max_retries=s.max_retries,
                         backoff_s=s.backoff_s, max_tokens=s.max_tokens)


def _replay(arg: str, s: LLMSettings) -> LLMBackend:
    from arcs.llm.replay import ReplayBackend

    return ReplayBackend(arg)


BACKENDS.register("offline", "feature-based reward writer; not an LLM, makes no calls (default)",
                  lambda: _offline)
BACKENDS.register("openai", "openai:MODEL on any OpenAI-compatible server (OpenAI, vLLM, Ollama, ...)",
                  lambda: _openai, extra="llm")
BACKENDS.register("replay", "replay:RUN_DIR answers from an earlier search's transcripts", lambda: _replay)


def make_backend(spec: str | None, settings: LLMSettings | None = None) -> LLMBackend:
    """Build the backend for ``spec`` (``None`` = offline)."""
    spec = spec or "offline"
    scheme, _, arg = spec.partition(":")
    return BACKENDS.get(scheme)(arg, settings or LLMSettings())
