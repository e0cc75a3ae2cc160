"""The openai backend against a local fake OpenAI-compatible server (real HTTP), alone and in the loop."""

import json

import pytest
from llm_fake_server import FakeOpenAI

from arcs.errors import ArcsError
from arcs.llm import LLMError, make_backend
from arcs.llm.base import GenerationRequest
from arcs.llm.openai_backend import OpenAIBackend
from arcs.llm.registry import LLMSettings
from arcs.runs.folder import write_json
from arcs.search.config import SearchConfig
from arcs.search.loop import RewardSearch

GOOD = '''Here is the reward:

```python
import numpy as np

class RewardCalculator:
    def __init__(self):
        self._wins = 0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        d = float(np.linalg.norm(s2[8:10]) - np.linalg.norm(s1[8:10]))
        t = 5.0 if victory_status == "win" else (-1.0 if victory_status == "loss" else 0.0)
        return -d + t, {"approach": -d, "terminal": t}
```
'''
NO_CODE = "I think you should reward the attacker for winning."
BROKEN = "```python\nclass RewardCalculator:\n    def compute(self:\n        return 0\n```"
HOSTILE = ("```python\nimport os\nclass RewardCalculator:\n    def compute(self, *a):\n"
           "        os.system('rm -rf ~')\n        return 0.0, {}\n```")


def backend(server, **kw):
    kw.setdefault("backoff_s", 0.01)
    return OpenAIBackend(model="fake-model", base_url=server.url, api_key="test-key", **kw)


def gen_request(call_id="r1-c0-a0"):
    from arcs.games import make_game

    g = make_game("pass2d")
    return GenerationRequest(call_id, 1, 0, 0, "sys", "write a reward", g.describe(), g.features())


def test_chat_answer_and_token_usage_are_recorded():
    with FakeOpenAI([GOOD]) as srv:
        b = backend(srv)
        b.check()
        reply = b.generate(gen_request())
    assert "class RewardCalculator" in reply.text
    assert reply.usage == {"prompt_tokens": 11, "completion_tokens": 7, "total_tokens": 18}
    assert reply.calls == 1 and reply.model == "fake-model"
    body = srv.requests[0]["body"]
    assert body["model"] == "fake-model" and body["temperature"] == 0.7
    assert [m["role"] for m in body["messages"]] == ["system", "user"]
    assert srv.requests[0]["auth"] == "Bearer test-key"


def test_429_then_success_is_retried():
    with FakeOpenAI([("status", 429), ("status", 503), GOOD]) as srv:
        reply = backend(srv).generate(gen_request())
    assert reply.calls == 3 and "RewardCalculator" in reply.text
    assert len(reply.meta["retried_errors"]) == 2


def test_timeout_is_retried_then_reported():
    with FakeOpenAI([("sleep", 2.0, GOOD), ("sleep", 2.0, GOOD)]) as srv:
        with pytest.raises(LLMError, match="after 2 tries"):
            backend(srv, timeout_s=0.3, max_retries=1).generate(gen_request())


def test_timeout_then_success():
    with FakeOpenAI([("sleep", 2.0, GOOD), GOOD]) as srv:
        reply = backend(srv, timeout_s=0.5, max_retries=2).generate(gen_request())
    assert reply.calls == 2


def test_client_error_is_not_retried():
    with FakeOpenAI([("status", 400), GOOD]) as srv:
        with pytest.raises(LLMError, match="400"):
            backend(srv).generate(gen_request())
        assert len(srv.requests) == 1


def test_missing_key_fails_fast(monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    with pytest.raises(ArcsError, match="needs an API key"):
        make_backend("openai:gpt-4o")


def test_local_server_needs_no_key(monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    with FakeOpenAI([GOOD]) as srv:
        b = make_backend("openai:fake-model", LLMSettings(base_url=srv.url, backoff_s=0.01))
        b.check()
        b.generate(gen_request())
    assert srv.requests[0]["auth"] == "Bearer EMPTY"


def test_unreachable_server_fails_fast_before_training(tmp_path):
    cfg = SearchConfig(game="pass2d", llm="openai:fake-model", llm_settings=LLMSettings(
        base_url="http://127.0.0.1:9/v1", api_key="k"))
    with pytest.raises(ArcsError, match="cannot reach the LLM server"):
        RewardSearch(cfg, tmp_path / "s", executor=NoTraining(), log=None)
    assert not (tmp_path / "s" / "round_1").exists()


# -- broken answers inside the search loop (training replaced by a stub executor) ----------------


class NoTraining:
    """An executor that 'trains' instantly: feedback where the win rate equals the candidate index/10."""

    name = "stub"

    def __init__(self):
        self.jobs = []

    def run(self, jobs, timeout_s):
        out = []
        for j in jobs:
            self.jobs.append(j.key)
            wr = int(j.key[-1]) / 10
            fb = [{"timesteps": 100 * (i + 1), "episodes": 5, "win_rate": wr, "episode_length": 50.0,
                   "total_reward": 1.0, "game_reward": 0.5, "components": {"terminal": wr}} for i in range(3)]
            res = {"key": j.key, "label": j.label, "status": "ok", "error": None, "feedback": fb, "metrics": [],
                   "timesteps": 300, "wall_s": 0.0}
            write_json(j.result_path, res)
            out.append(res)
        return out

    def close(self):
        pass


def search(tmp_path, srv, rounds=1, candidates=2, **kw):
    cfg = SearchConfig(game="pass2d", llm="openai:fake-model", rounds=rounds, candidates=candidates,
                       max_regenerations=kw.pop("max_regenerations", 2),
                       llm_settings=LLMSettings(base_url=srv.url, api_key="k", backoff_s=0.01))
    return RewardSearch(cfg, tmp_path / "s", executor=NoTraining(), log=None).run()


def test_broken_answers_are_sent_back_and_retried(tmp_path):
    script = [NO_CODE, BROKEN, GOOD,  # candidate 0: two refusals, then accepted
              HOSTILE, HOSTILE, HOSTILE,  # candidate 1: refused three times: a failed candidate
              '{"best": 0, "reason": "only one trained"}']
    with FakeOpenAI(script) as srv:
        res = search(tmp_path, srv)
    calls = tmp_path / "s" / "calls"
    # the error of each refused answer is in the next prompt
    p1 = (calls / "r1-c0-a1" / "prompt.md").read_text()
    assert "previous answer was refused" in p1 and "no ```python code block" in p1
    p2 = (calls / "r1-c0-a2" / "prompt.md").read_text()
    assert "does not parse" in p2
    v = json.loads((calls / "r1-c1-a0" / "validation.json").read_text())
    assert not v["ok"] and "import of 'os'" in v["error"]
    cand1 = json.loads((tmp_path / "s" / "round_1" / "candidate_1" / "candidate.json").read_text())
    assert not cand1["accepted"] and cand1["calls"] == ["r1-c1-a0", "r1-c1-a1", "r1-c1-a2"]
    assert res.summary["rounds"][0]["candidates"][1]["status"] == "refused"
    assert res.summary["selected"]["key"] == "r1c0"
    assert res.summary["usage"]["calls"] == 7 and res.summary["usage"]["total_tokens"] == 7 * 18
    from arcs.rewards.sandbox import check_source

    check_source(res.selected.read_text())


def test_evaluator_naming_no_candidate_falls_back_to_win_rate(tmp_path):
    with FakeOpenAI([GOOD, GOOD, "The second one looks best."]) as srv:
        res = search(tmp_path, srv)
    ev = json.loads((tmp_path / "s" / "round_1" / "evaluation.json").read_text())
    assert ev["fallback"] and "no JSON object" in ev["fallback_reason"]
    assert ev["index"] == 1 and ev["reason"].startswith("fallback: highest final win rate")
    assert res.summary["selected"]["key"] == "r1c1"


@pytest.mark.parametrize("answer", ['{"best": 7, "reason": "x"}', '{"best": "first"}', '{"winner": 0}'])
def test_evaluator_out_of_range_or_malformed_falls_back(tmp_path, answer):
    with FakeOpenAI([GOOD, GOOD, answer]) as srv:
        search(tmp_path, srv)
    ev = json.loads((tmp_path / "s" / "round_1" / "evaluation.json").read_text())
    assert ev["fallback"] and ev["index"] == 1


def test_later_rounds_show_best_reward_feedback_and_failures(tmp_path):
    script = [GOOD, HOSTILE, '{"best": 0, "reason": "r1"}',  # round 1 (no regeneration)
              GOOD, GOOD, '```json\n{"best": 2, "reason": "the incumbent is still best"}\n```']
    with FakeOpenAI(script) as srv:
        res = search(tmp_path, srv, rounds=2, max_regenerations=0)
    calls = tmp_path / "s" / "calls"
    r1 = (calls / "r1-c0-a0" / "prompt.md").read_text()
    assert "best reward so far" not in r1 and "obs[" in r1 and "victory_status" in r1
    r2 = (calls / "r2-c0-a0" / "prompt.md").read_text()
    assert "The best reward so far (round 1 candidate 0)" in r2 and "winning_rate" in r2
    assert "Candidates that failed" in r2 and "import of 'os'" in r2
    ev = (calls / "r2-eval" / "prompt.md").read_text()
    assert "Candidate 2: round 1 candidate 0" in ev
    assert res.summary["selected"]["key"] == "r1c0"  # the evaluator kept the incumbent


def test_replay_repeats_a_search_with_zero_calls(tmp_path):
    script = [GOOD, GOOD, '{"best": 1, "reason": "x"}']
    with FakeOpenAI(script) as srv:
        first = search(tmp_path, srv)
    cfg = SearchConfig(game="pass2d", llm=f"replay:{tmp_path / 's'}", rounds=1, candidates=2)
    again = RewardSearch(cfg, tmp_path / "again", executor=NoTraining(), log=None).run()
    assert again.selected.read_text().split("\n", 2)[2] == first.selected.read_text().split("\n", 2)[2]
    assert again.summary["usage"]["network_calls"] == 0
