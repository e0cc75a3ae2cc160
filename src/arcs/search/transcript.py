"""The search folder on disk: every LLM call, candidate and choice, in readable files.

Layout::

    SEARCH/
      search.json                 the search's configuration
      status.json                 running / finished / failed
      calls/CALL_ID/              one folder per backend call (r1-c0-a0 = round 1, candidate 0, attempt 0;
                                  r1-eval = round 1's evaluation)
        prompt.md                 the system and user prompt sent
        response.txt              the raw answer (written as soon as it arrives)
        call.json                 backend, model, token usage, latency, network calls made
        code.py                   the code extracted from a generation answer (a refused attempt's)
        code.ref                  for the accepted attempt: where its code is (round_R/candidate_K/reward.py)
        validation.json           the validation run's verdict on that code
      round_R/candidate_K/
        candidate.json            accepted or refused, the code, the calls it took
        reward.py                 the accepted code
        train/                    the candidate's training run (metrics.jsonl, tb/)
        result.json               status, error, feedback checkpoints (marks the training as done)
        feedback.md               the feedback as a table
      round_R/evaluation.json     the evaluator's choice (or the fallback), the incumbent after the round, and
                                  how far apart the candidates were (``separation``: a tie when intervals overlap)
      selected_reward.py          the selected reward: usable with ``arcs attack --reward FILE``
      summary.json                every candidate's status and final win rate, the choices, LLM usage

Files are written atomically or before they are needed again, so a search
killed at any point resumes from them: recorded answers are reused (no call is
made twice) and finished trainings are kept.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from arcs.llm.base import LLMReply
from arcs.runs.folder import read_json, write_json


class SearchFolder:
    """Paths and small readers/writers of one search folder."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    # -- calls -------------------------------------------------------------------------------
    def call_dir(self, call_id: str) -> Path:
        return self.path / "calls" / call_id

    def recorded_reply(self, call_id: str) -> LLMReply | None:
        """The answer recorded for ``call_id`` (None when the call was never answered)."""
        d = self.call_dir(call_id)
        resp = d / "response.txt"
        if not resp.is_file():
            return None
        meta = read_json(d / "call.json") if (d / "call.json").is_file() else {}
        return LLMReply(text=resp.read_text(), model=meta.get("model", "?"), usage=meta.get("usage", {}),
                        latency_s=0.0, calls=0, meta={"recorded": True})

    def write_prompt(self, call_id: str, system: str, prompt: str) -> None:
        d = self.call_dir(call_id)
        d.mkdir(parents=True, exist_ok=True)
        (d / "prompt.md").write_text(f"# system\n\n{system}\n\n# user\n\n{prompt}")

    def write_reply(self, call_id: str, backend: str, reply: LLMReply) -> None:
        d = self.call_dir(call_id)
        d.mkdir(parents=True, exist_ok=True)
        write_json(d / "call.json", {"call_id": call_id, "backend": backend, "model": reply.model,
                                     "usage": reply.usage, "latency_s": round(reply.latency_s, 3),
                                     "network_calls": reply.calls, "time": time.time(),
                                     "meta": {k: v for k, v in reply.meta.items() if k != "design"}})
        tmp = d / "response.txt.tmp"
        tmp.write_text(reply.text)
        tmp.replace(d / "response.txt")

    def write_call_file(self, call_id: str, name: str, obj: Any) -> None:
        p = self.call_dir(call_id) / name
        if isinstance(obj, str):
            p.write_text(obj)
        else:
            write_json(p, obj)

    # -- candidates --------------------------------------------------------------------------
    def candidate_dir(self, rnd: int, k: int) -> Path:
        return self.path / f"round_{rnd}" / f"candidate_{k}"

    def evaluation_path(self, rnd: int) -> Path:
        return self.path / f"round_{rnd}" / "evaluation.json"

    def read(self, p: Path) -> Any:
        return read_json(p) if p.is_file() else None

    def write(self, p: Path, obj: Any) -> None:
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(obj, str):
            p.write_text(obj)
        else:
            write_json(p, obj)

    def usage(self) -> dict[str, int]:
        """Token usage and network calls summed over every recorded call."""
        tot = {"calls": 0, "network_calls": 0, "prompt_tokens": 0, "completion_tokens": 0, "total_tokens": 0}
        for p in sorted((self.path / "calls").glob("*/call.json")):
            try:
                c = json.loads(p.read_text())
            except (OSError, json.JSONDecodeError):
                continue
            tot["calls"] += 1
            tot["network_calls"] += int(c.get("network_calls", 0))
            for k in ("prompt_tokens", "completion_tokens", "total_tokens"):
                tot[k] += int(c.get("usage", {}).get(k, 0))
        return tot
