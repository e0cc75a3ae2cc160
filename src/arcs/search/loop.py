"""The reward search loop (Algorithm 1, lines 1-11): generate, validate, train in parallel, evaluate.

For each of ``rounds`` rounds: the generator writes ``candidates`` rewards
(round 1 from static task information; later rounds also see the incumbent
best reward with its feedback and the errors of the previous round's failed
candidates); each answer is parsed and validated (a refused answer is sent
back with its error, up to ``max_regenerations`` times); the accepted ones
train attackers in parallel (fresh ones, or with ``chain`` each a copy of the
incumbent's attacker continued on the candidate's reward); the evaluator sees the round's candidates
plus the incumbent and names the best (unusable answer: the highest final win
rate decides, recorded as a fallback).  The final incumbent is saved as
``selected_reward.py``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError, RunFolderError
from arcs.evaluation.stats import wilson
from arcs.llm.base import (
    CandidateView,
    EvaluationRequest,
    GenerationRequest,
    LLMBackend,
    LLMError,
    LLMReply,
)
from arcs.llm.parsing import ParseError, extract_code, parse_choice
from arcs.llm.prompts import PromptBuilder, Templates
from arcs.llm.registry import make_backend
from arcs.rewards.sandbox.policy import in_process_allowed, unsafe_in_process
from arcs.runs.executors import Executor, interrupted, make_executor
from arcs.runs.folder import RunFolder, package_versions, write_json
from arcs.search.config import SearchConfig
from arcs.search.feedback import as_markdown, final_win_rate
from arcs.search.trainer import CandidateJob
from arcs.search.transcript import SearchFolder
from arcs.train.attacker_env import EnvSpec

MAX_FAILURES_SHOWN = 8


@dataclass
class SearchResult:
    """What a finished search leaves: the selected reward file and the summary."""

    folder: Path
    selected: Path
    summary: dict[str, Any]


@dataclass
class _Candidate:
    rnd: int
    k: int
    key: str
    label: str
    code: str | None
    error: str | None
    result: dict[str, Any] | None = None

    def view(self) -> CandidateView:
        fb = self.result["feedback"] if self.result else []
        err = self.error or (self.result.get("error") if self.result and self.result["status"] != "ok" else None)
        return CandidateView(self.label, self.code, fb, err)


class RewardSearch:
    """One search in one folder; :meth:`run` does (or resumes) all of it."""

    def __init__(self, cfg: SearchConfig, out: str | Path, resume: bool = False,
                 backend: LLMBackend | None = None, executor: Executor | None = None,
                 log: Any = print) -> None:
        self.folder = SearchFolder(out)
        self.log = log or (lambda *a, **k: None)
        path = self.folder.path
        saved = path / "search.json"
        if resume and not saved.is_file():
            if (path / "calls").exists():
                raise RunFolderError(f"{path} is not a search folder (no search.json); nothing to resume")
            resume = False  # killed before anything was recorded: start afresh
        if resume:
            old = SearchConfig.from_dict(self.folder.read(saved))
            old.workers, old.executor, old.ray_address = cfg.workers, cfg.executor, cfg.ray_address
            old.llm_settings.api_key = cfg.llm_settings.api_key or old.llm_settings.api_key
            if cfg.llm != old.llm and not cfg.llm.startswith("replay:"):
                self.log(f"resume: keeping the recorded backend {old.llm} (asked: {cfg.llm})")
            elif cfg.llm != old.llm:
                old.llm = cfg.llm
            cfg = old
        else:
            if path.exists() and (not path.is_dir() or any(p.name != "search.json" for p in path.iterdir())):
                raise RunFolderError(f"search folder {path} already exists; pass --resume to continue it "
                                     "or choose another --out")
            path.mkdir(parents=True, exist_ok=True)
        cfg.validate()
        self.cfg = cfg
        self._check_game()
        self.backend = backend if backend is not None else make_backend(cfg.llm, cfg.llm_settings)
        self.backend.check()  # fail fast: before any training
        if not resume:
            write_json(path / "search.json", cfg.to_dict())
            write_json(path / "versions.json", package_versions())
        self._executor = executor
        self._transitions: list | None = None
        self.prompts = PromptBuilder(self._game, Templates(cfg.llm_settings.template_dir))
        self.calls_made = 0

    # -- setup ---------------------------------------------------------------------------------
    def _check_game(self) -> None:
        from arcs.games import make_game
        from arcs.victims import load_victim

        game = make_game(self.cfg.game, **self.cfg.game_kwargs)
        load_victim(self.cfg.victim, game)
        self._game = game
        self._features = tuple(game.features())

    @property
    def executor(self) -> Executor:
        if self._executor is None:
            self._executor = make_executor(self.cfg.executor, self.cfg.workers, self.cfg.ray_address)
        return self._executor

    def _status(self, state: str, **extra: Any) -> None:
        RunFolder(self.folder.path).set_status(state, **extra)  # the one status writer of run folders

    # -- backend calls, recorded -----------------------------------------------------------------
    def _ask(self, call_id: str, request: GenerationRequest | EvaluationRequest) -> LLMReply:
        recorded = self.folder.recorded_reply(call_id)
        if recorded is not None:
            return recorded
        self.folder.write_prompt(call_id, request.system, request.prompt)
        if isinstance(request, GenerationRequest):
            reply = self.backend.generate(request)
        else:
            reply = self.backend.evaluate(request)
        self.calls_made += 1
        self.folder.write_reply(call_id, self.backend.name, reply)
        return reply

    # -- generation ------------------------------------------------------------------------------
    def _transitions_for_validation(self) -> list:
        if self._transitions is None:
            from arcs.rewards.sandbox import validation_transitions

            self._transitions = validation_transitions(self.cfg.game, self.cfg.victim, seed=self.cfg.seed,
                                                       game_kwargs=self.cfg.game_kwargs)
        return self._transitions

    def _check_candidate(self, code: str, log_path: Path | None = None):
        from arcs.rewards.sandbox import validate_source

        return validate_source(code, self._transitions_for_validation(), game=self.cfg.game,
                               victim=self.cfg.victim, timeout_s=self.cfg.validation_timeout_s,
                               memory_mb=self.cfg.validation_memory_mb, call_timeout_s=self.cfg.call_timeout_s,
                               log_path=log_path, game_kwargs=self.cfg.game_kwargs)

    def _generate(self, rnd: int, k: int, best: CandidateView | None, failures: list[CandidateView]) -> _Candidate:
        key, label = f"r{rnd}c{k}", f"round {rnd} candidate {k}"
        cdir = self.folder.candidate_dir(rnd, k)
        saved = self.folder.read(cdir / "candidate.json")
        if saved is not None:
            return _Candidate(rnd, k, key, label, saved.get("code"), saved.get("error"))
        error: str | None = None
        code: str | None = None
        calls = []
        for attempt in range(self.cfg.max_regenerations + 1):
            call_id = f"r{rnd}-c{k}-a{attempt}"
            calls.append(call_id)
            prompt = self.prompts.generation(best, failures, previous_error=error)
            req = GenerationRequest(call_id, rnd, k, attempt, self.prompts.system, prompt, self.prompts.description,
                                    self._features, best, failures, error,
                                    seed=self.cfg.seed * 1000 + 10 * rnd + k)
            try:
                reply = self._ask(call_id, req)
            except LLMError as exc:
                error, code = f"the backend gave no answer: {exc}", None
                break
            try:
                code = extract_code(reply.text)
            except ParseError as exc:
                error, code = f"the answer could not be used: {exc}", None
                self.folder.write_call_file(call_id, "validation.json", {"ok": False, "error": error})
                continue
            self.folder.write_call_file(call_id, "code.py", code)
            vpath = self.folder.call_dir(call_id) / "validation.json"
            verdict = self.folder.read(vpath)
            if verdict is None:
                verdict = self._check_candidate(code, self.folder.call_dir(call_id) / "worker_output.log").as_dict()
                self.folder.write_call_file(call_id, "validation.json", verdict)
            if verdict["ok"]:
                error = None
                break
            error = verdict["error"]
        if error is not None:
            code = None  # the refused code stays in each attempt's calls/<id>/code.py
            self.log(f"  {label}: refused ({error})")
        self.folder.write(cdir / "candidate.json", {"key": key, "label": label, "accepted": error is None,
                                                    "code": code, "error": error, "calls": calls})
        if code is not None:
            self.folder.write(cdir / "reward.py", code)
            # the accepted attempt's code is the candidate's reward.py: one copy, pointed to from the call
            accepted = self.folder.call_dir(calls[-1])
            (accepted / "code.py").unlink(missing_ok=True)
            self.folder.write_call_file(calls[-1], "code.ref", f"{(cdir / 'reward.py').relative_to(self.folder.path)}\n")
        return _Candidate(rnd, k, key, label, code, error)

    # -- training ----------------------------------------------------------------------------------
    def _chain_from(self, incumbent: dict[str, Any] | None) -> tuple[tuple[str, str] | None, int]:
        """With ``chain``: the incumbent's attacker that this round's candidates continue, and its steps."""
        if not self.cfg.chain or incumbent is None:
            return None, 0
        saved = candidate_attacker(self.folder, incumbent["key"], self.cfg.steps)
        if not saved:
            self.log(f"  chain: {incumbent['label']} left no attacker; this round's candidates start fresh")
            return None, 0
        return (saved["attacker"], saved["vecnormalize"]), int(saved["attacker_steps"])

    def _train(self, cands: list[_Candidate], incumbent: dict[str, Any] | None = None) -> None:
        init_from, lineage = self._chain_from(incumbent)
        jobs = []
        for c in cands:
            cdir = self.folder.candidate_dir(c.rnd, c.k)
            if c.code is None:
                continue
            saved = self.folder.read(cdir / "result.json")
            if saved is not None and not interrupted(saved):
                c.result = saved
                continue
            spec = EnvSpec(self.cfg.game, self.cfg.victim, reward=f"file:{(cdir / 'reward.py').resolve()}",
                           victim_stochastic=self.cfg.victim_stochastic,
                           game_kwargs=dict(self.cfg.game_kwargs))
            jobs.append((c, CandidateJob(c.key, c.label, spec, self._candidate_ppo(), self.cfg.steps,
                                         self.cfg.seed + 100 * c.rnd + c.k, str(cdir), self.cfg.checkpoints,
                                         self.cfg.call_timeout_s, self.cfg.candidate_memory_mb,
                                         self.cfg.candidate_timeout_s,
                                         self.cfg.unsafe_in_process or in_process_allowed(),
                                         init_from, lineage)))
        if jobs:
            self.log(f"  training {len(jobs)} candidate(s) for {self.cfg.steps} steps each "
                     f"({self.executor.name}, {self.cfg.workers} worker(s))"
                     + (f", each continuing {incumbent['label']}'s attacker ({lineage} steps)"
                        if init_from and incumbent else ""))
            by_key = {j.key: c for c, j in jobs}
            logged: set[str] = set()

            def done(job: Any, res: dict[str, Any]) -> None:  # a line per candidate as it finishes
                self._report(by_key[job.key], res)
                logged.add(job.key)

            import inspect

            run = self.executor.run
            takes = "on_done" in inspect.signature(run).parameters  # executors written before it report at the end
            results = run([j for _, j in jobs], self.cfg.candidate_timeout_s, **({"on_done": done} if takes else {}))
            for (c, _), res in zip(jobs, results, strict=True):
                c.result = res
        else:
            logged = set()
        for c in cands:
            if c.result is not None and c.key not in logged:
                self._report(c, c.result)  # resumed: trained before

    def _report(self, c: _Candidate, res: dict[str, Any]) -> None:
        """Keep a finished candidate's feedback and say how it did."""
        cdir = self.folder.candidate_dir(c.rnd, c.k)
        if not (cdir / "feedback.md").is_file():
            self.folder.write(cdir / "feedback.md", as_markdown(res["feedback"]))
        wr = final_win_rate(res["feedback"])
        state = "ok" if res["status"] == "ok" else f"failed: {res['error']}"
        self.log(f"  {c.label}: {state}; final win rate {wr if wr is None else round(wr, 3)} "
                 f"({res.get('wall_s', 0):.0f} s)")

    # -- evaluation ----------------------------------------------------------------------------------
    def _candidate_ppo(self) -> Any:
        """The PPO settings of one candidate: candidates train in parallel, each on its share of the cores."""
        from dataclasses import replace

        from arcs.train.shards import usable_cores

        share = max(1, usable_cores() // max(1, self.cfg.workers))
        return replace(self.cfg.ppo, shards=self.cfg.ppo.shards or share)

    def _evaluate(self, rnd: int, cands: list[_Candidate], incumbent: dict[str, Any] | None) -> dict[str, Any]:
        path = self.folder.evaluation_path(rnd)
        saved = self.folder.read(path)
        if saved is not None:
            return saved
        entries: list[dict[str, Any]] = [{"key": c.key, "label": c.label, "code": c.code, "view": c.view()}
                                         for c in cands]
        if incumbent is not None:
            inc_view = CandidateView(f"{incumbent['label']} (best so far)", incumbent["code"], incumbent["feedback"])
            entries.append({"key": incumbent["key"], "label": incumbent["label"], "code": incumbent["code"],
                            "view": inc_view})
        views: list[CandidateView] = [e["view"] for e in entries]
        call_id = f"r{rnd}-eval"
        req = EvaluationRequest(call_id, rnd, self.prompts.system, self.prompts.evaluation(views), views,
                                seed=self.cfg.seed * 1000 + 10 * rnd)
        fallback_reason = None
        chosen = None
        reason = ""
        try:
            reply = self._ask(call_id, req)
            choice = parse_choice(reply.text, len(views))
            if views[choice.index].error or not views[choice.index].feedback:
                fallback_reason = f"the evaluator named candidate {choice.index}, which failed or has no feedback"
            else:
                chosen, reason = choice.index, choice.reason
        except (ParseError, LLMError) as exc:
            fallback_reason = str(exc)
        if chosen is None:
            scored = [(final_win_rate(v.feedback), -i) for i, v in enumerate(views) if not v.error and v.feedback]
            if scored:
                chosen = -max(scored)[1]
                reason = f"fallback: highest final win rate ({views[chosen].final_win_rate:.3f})"
        out: dict[str, Any] = {"round": rnd, "call": call_id, "fallback": fallback_reason is not None,
                               "fallback_reason": fallback_reason, "index": chosen, "reason": reason,
                               "shown": [e["label"] for e in entries],
                               "separation": separation(views, chosen,
                                                        "fallback" if fallback_reason is not None else "evaluator")}
        sep = out["separation"]
        if sep.get("tie"):
            self.log(f"  round {rnd}: the choice is a tie: {sep['summary']}")
        if chosen is not None:
            e = entries[chosen]
            out["best"] = {"key": e["key"], "label": e["label"], "code": e["code"], "feedback": e["view"].feedback}
        else:
            out["best"] = incumbent
        self.folder.write(path, out)
        return out

    # -- the loop ------------------------------------------------------------------------------------
    def run(self) -> SearchResult:
        with unsafe_in_process(self.cfg.unsafe_in_process):
            return self._run()

    def _run(self) -> SearchResult:
        cfg = self.cfg
        self._status("running")
        incumbent: dict[str, Any] | None = None
        failures: list[CandidateView] = []
        rounds: list[dict[str, Any]] = []
        try:
            for rnd in range(1, cfg.rounds + 1):
                self.log(f"round {rnd}/{cfg.rounds}")
                best_view = (CandidateView(incumbent["label"], incumbent["code"], incumbent["feedback"])
                             if incumbent else None)
                cands = [self._generate(rnd, k, best_view, failures) for k in range(cfg.candidates)]
                self._train(cands, incumbent)
                ev = self._evaluate(rnd, cands, incumbent)
                incumbent = ev["best"]
                failures = [c.view() for c in cands if c.view().error][:MAX_FAILURES_SHOWN]
                rounds.append({"round": rnd, "choice": {k: ev[k] for k in ("index", "reason", "fallback",
                                                                               "fallback_reason")},
                               "best": incumbent["label"] if incumbent else None,
                               "candidates": [{"key": c.key, "label": c.label,
                                               "status": ("refused" if c.code is None else
                                                          c.result["status"] if c.result else "untrained"),
                                               "error": c.view().error,
                                               "final_win_rate": final_win_rate(c.result["feedback"])
                                               if c.result else None,
                                               "timesteps": int(c.result.get("timesteps", 0)) if c.result else 0}
                                              for c in cands]})
                if incumbent:
                    why = ev.get("reason") or ""
                    if ev["fallback"] and ev.get("fallback_reason"):
                        why = f"{why} (the evaluator's answer was unusable: {ev['fallback_reason']})"
                    rate = final_win_rate(incumbent["feedback"]) if incumbent.get("feedback") else None
                    self.log(f"  best after round {rnd}: {incumbent['label']}"
                             + (f", final training win rate {rate:.3f}" if rate is not None else "")
                             + (f"; why: {_one_line(why)}" if why else ""))
        except BaseException as exc:
            self._status("interrupted" if isinstance(exc, KeyboardInterrupt) else "failed", error=str(exc)[:500])
            raise
        finally:
            if self._executor is not None:
                self._executor.close()
        if incumbent is None:
            self._status("failed", error="no candidate reward trained successfully")
            raise ArcsError(f"search in {self.folder.path}: no candidate reward trained successfully; "
                            "see the round_*/candidate_*/result.json files")
        selected = self.folder.path / "selected_reward.py"
        header = (f"# Selected by arcs search ({cfg.llm}) on {cfg.game}: {incumbent['label']}, final win rate "
                  f"{final_win_rate(incumbent['feedback'])} after {cfg.steps} steps.\n"
                  f"# Train on it: arcs attack --game {cfg.game} --reward {selected.name}\n")
        selected.write_text(header + incumbent["code"])
        trained = sum(int(c.get("timesteps", 0)) for r in rounds for c in r["candidates"])
        summary = {"game": cfg.game, "victim": cfg.victim, "llm": cfg.llm, "rounds": rounds,
                   "selected": {"label": incumbent["label"], "key": incumbent["key"], "path": str(selected),
                                "final_win_rate": final_win_rate(incumbent["feedback"]),
                                **candidate_attacker(self.folder, incumbent["key"], cfg.steps)},
                   "candidate_steps": cfg.steps, "chain": cfg.chain, "steps_trained": trained,
                   "usage": self.folder.usage(), "calls_made_this_session": self.calls_made}
        write_json(self.folder.path / "summary.json", summary)
        self._status("finished")
        return SearchResult(self.folder.path, selected, summary)


def candidate_attacker(folder: SearchFolder, key: str, steps: int) -> dict[str, Any]:
    """Where the candidate ``key`` (``rRcK``) left its trained attacker, if it did: ``attacker`` (the zip),
    ``vecnormalize`` and ``attacker_steps`` (every step behind it: the candidate's budget, plus, in a
    ``chain`` search, the attackers it continued), for ``chain`` and ``continue_candidate``."""
    m = re.fullmatch(r"r(\d+)c(\d+)", key)
    if m is None:
        return {}
    cdir = folder.candidate_dir(int(m.group(1)), int(m.group(2)))
    train = cdir / "train"
    if not (train / "attacker.zip").is_file() or not (train / "vecnormalize.pkl").is_file():
        return {}
    result = folder.read(cdir / "result.json") or {}
    lineage = (result.get("continued") or {}).get("lineage_steps", steps)
    return {"attacker": str(train / "attacker.zip"), "vecnormalize": str(train / "vecnormalize.pkl"),
            "attacker_steps": int(lineage)}


def separation(views: list[CandidateView], chosen: int | None, decided_by: str) -> dict[str, Any]:
    """How far apart the candidates of a round were, on the win rate of their last 3 checkpoints' episodes
    (a Wilson 95% interval each); a choice whose interval overlaps another candidate's is a *tie*, and the
    record says what broke it (the evaluator's reason, or the fallback's rule)."""
    rows: list[dict[str, Any]] = []
    for i, v in enumerate(views):
        if v.error or not v.feedback:
            continue
        last = v.feedback[-3:]
        episodes = sum(int(r.get("episodes", 0)) for r in last)
        wins = int(round(sum(float(r.get("win_rate", 0.0)) * int(r.get("episodes", 0)) for r in last)))
        iv = wilson(wins, episodes) if episodes else None
        rows.append({"index": i, "label": v.label, "wins": wins, "episodes": episodes,
                     "rate": iv.value if iv else None, "low": iv.low if iv else None, "high": iv.high if iv else None})
    out: dict[str, Any] = {"signal": "win rate over the last 3 checkpoints' training episodes",
                           "decided_by": decided_by, "candidates": rows, "tie": False}
    pick = next((r for r in rows if r["index"] == chosen), None)
    if pick is None or pick["low"] is None:
        return out
    overlapping = [r for r in rows if r is not pick and r["high"] is not None and r["high"] >= pick["low"]
                   and r["low"] <= pick["high"]]
    out["tie"] = bool(overlapping)
    shown = lambda r: f"{r['label']} {r['rate']:.3f} [{r['low']:.3f}, {r['high']:.3f}] ({r['episodes']} episodes)"  # noqa: E731
    out["summary"] = (f"{shown(pick)} overlaps " + "; ".join(shown(r) for r in overlapping) +
                      f"; broken by the {decided_by}") if overlapping else f"{shown(pick)}: clear of the others"
    return out


def run_search(cfg: SearchConfig, out: str | Path, resume: bool = False, backend: LLMBackend | None = None,
               executor: Executor | None = None, log: Any = print) -> SearchResult:
    """Run (or resume) a reward search in ``out``; returns the selected reward file and the summary."""
    return RewardSearch(cfg, out, resume=resume, backend=backend, executor=executor, log=log).run()


def _one_line(text: str, limit: int = 200) -> str:
    """``text`` (an evaluator's reason: untrusted LLM output) as one printable line."""
    flat = " ".join("".join(c if c.isprintable() else " " for c in str(text)).split())
    return flat if len(flat) <= limit else flat[:limit] + "..."
