"""``openai:MODEL``: any OpenAI-compatible chat server through the official ``openai`` package.

The same backend serves OpenAI (default model ``gpt-4o``, as in the paper),
vLLM, Ollama, llama.cpp's server and LM Studio: set ``base_url`` (config or
``OPENAI_BASE_URL``) and the key (config, or the environment variable named by
``api_key_env``, default ``OPENAI_API_KEY``).  A key is required for the
OpenAI service itself; for another ``base_url`` a missing key is sent as
``"EMPTY"`` (local servers ignore it).  Timeouts and retries are ours: the
client's own retries are switched off, and 429, 5xx, timeouts and connection
errors are retried with exponential backoff; token usage is recorded per call.
"""

from __future__ import annotations

import os
import time
from typing import Any

from arcs.errors import ArcsError
from arcs.llm.base import EvaluationRequest, GenerationRequest, LLMError, LLMReply

OPENAI_URL = "https://api.openai.com/v1"


class OpenAIBackend:
    """Chat completions against an OpenAI-compatible server."""

    def __init__(self, model: str = "gpt-4o", base_url: str | None = None, api_key: str | None = None,
                 api_key_env: str = "OPENAI_API_KEY", temperature: float = 0.7, timeout_s: float = 120.0,
                 max_retries: int = 4, backoff_s: float = 2.0, max_tokens: int | None = 4096,
                 check_timeout_s: float = 10.0) -> None:
        try:
            import openai
        except ImportError:
            raise ArcsError("the openai backend needs the openai package: pip install 'arcs[llm]'") from None
        self._openai = openai
        self.model = model or "gpt-4o"
        self.name = f"openai:{self.model}"
        self.base_url = base_url or os.environ.get("OPENAI_BASE_URL") or OPENAI_URL
        key = api_key or os.environ.get(api_key_env)
        if not key:
            if self.base_url.rstrip("/") == OPENAI_URL:
                raise ArcsError(f"the openai backend needs an API key: set {api_key_env} (or llm.api_key in "
                                "the config), or point llm.base_url / OPENAI_BASE_URL at a local server")
            key = "EMPTY"
        self.temperature = temperature
        self.timeout_s = timeout_s
        self.max_retries = max_retries
        self.backoff_s = backoff_s
        self.max_tokens = max_tokens
        self.check_timeout_s = check_timeout_s
        self.client = openai.OpenAI(api_key=key, base_url=self.base_url, timeout=timeout_s, max_retries=0)

    def check(self) -> None:
        """Reach the server once (``GET /models``) so a wrong URL fails before any training."""
        o = self._openai
        try:
            self.client.with_options(timeout=self.check_timeout_s).models.list()
        except o.AuthenticationError as exc:
            raise ArcsError(f"{self.base_url} refused the API key: {_msg(exc)}") from None
        except (o.APIConnectionError, o.APITimeoutError) as exc:
            raise ArcsError(f"cannot reach the LLM server at {self.base_url}: {_msg(exc)}") from None
        except o.APIStatusError:
            pass  # reachable; some servers do not implement /models

    def _chat(self, system: str, prompt: str, meta: dict[str, Any]) -> LLMReply:
        o = self._openai
        messages = [{"role": "system", "content": system}, {"role": "user", "content": prompt}]
        t0 = time.perf_counter()
        attempts = 0
        errors: list[str] = []
        while True:
            attempts += 1
            try:
                kwargs: dict[str, Any] = {"model": self.model, "messages": messages,
                                          "temperature": self.temperature}
                if self.max_tokens:
                    kwargs["max_tokens"] = self.max_tokens
                resp = self.client.chat.completions.create(**kwargs)
                break
            except (o.RateLimitError, o.APITimeoutError, o.APIConnectionError, o.InternalServerError) as exc:
                errors.append(f"{type(exc).__name__}: {_msg(exc)}")
            except o.APIStatusError as exc:
                if exc.status_code < 500:
                    raise LLMError(f"{self.base_url} answered {exc.status_code}: {_msg(exc)}") from None
                errors.append(f"{type(exc).__name__} {exc.status_code}: {_msg(exc)}")
            if attempts > self.max_retries:
                raise LLMError(f"no answer from {self.base_url} after {attempts} tries: {errors[-1]}")
            time.sleep(self.backoff_s * 2 ** (attempts - 1))
        text = ""
        if resp.choices:
            text = resp.choices[0].message.content or ""
        usage = {}
        if resp.usage is not None:
            usage = {k: int(getattr(resp.usage, k) or 0)
                     for k in ("prompt_tokens", "completion_tokens", "total_tokens")}
        return LLMReply(text=text, model=resp.model or self.model, usage=usage,
                        latency_s=time.perf_counter() - t0, calls=attempts,
                        meta={**meta, "retried_errors": errors})

    def generate(self, request: GenerationRequest) -> LLMReply:
        return self._chat(request.system, request.prompt, {"call_id": request.call_id})

    def evaluate(self, request: EvaluationRequest) -> LLMReply:
        return self._chat(request.system, request.prompt, {"call_id": request.call_id})


def _msg(exc: Exception, limit: int = 300) -> str:
    text = str(getattr(exc, "message", None) or exc).replace("\n", " ")
    return text if len(text) <= limit else text[:limit] + "..."
