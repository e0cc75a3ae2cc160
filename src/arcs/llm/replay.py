"""``replay:RUN_DIR``: answers from the transcripts of an earlier search, with zero LLM calls."""

from __future__ import annotations

from pathlib import Path

from arcs.errors import ArcsError
from arcs.llm.base import EvaluationRequest, GenerationRequest, LLMError, LLMReply


class ReplayBackend:
    """Looks each request's ``call_id`` up in ``RUN_DIR/search/calls/CALL_ID/response.txt``."""

    def __init__(self, run_dir: str | Path) -> None:
        self.run_dir = Path(run_dir)
        self.name = f"replay:{self.run_dir}"
        self.calls_dir = self._find_calls(self.run_dir)

    @staticmethod
    def _find_calls(run_dir: Path) -> Path:
        for cand in (run_dir / "search" / "calls", run_dir / "calls"):
            if cand.is_dir():
                return cand
        raise ArcsError(f"replay: {run_dir} holds no recorded LLM calls (search/calls/)")

    def check(self) -> None:
        return None

    def _answer(self, call_id: str) -> LLMReply:
        p = self.calls_dir / call_id / "response.txt"
        if not p.is_file():
            raise LLMError(f"replay: {self.run_dir} has no recorded answer for call {call_id}")
        return LLMReply(text=p.read_text(), model=f"replay:{call_id}", calls=0)

    def generate(self, request: GenerationRequest) -> LLMReply:
        return self._answer(request.call_id)

    def evaluate(self, request: EvaluationRequest) -> LLMReply:
        return self._answer(request.call_id)
