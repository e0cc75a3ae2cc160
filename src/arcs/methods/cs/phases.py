"""The phases of the CS pipeline, each owning one sub-folder of the run folder.

``pre/`` -> ``mask/`` (and its validation, the gate) -> ``plain/`` -> ``cs/`` ->
evaluation (``eval.json``, ``report.md`` at the top).  A phase whose folder holds ``done.json`` is finished
and is only read back, so a killed run resumes at the phase and checkpoint it
reached.
"""

from __future__ import annotations

import dataclasses
import pickle
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np

from arcs.attackers import resolve_attacker
from arcs.config import AttackConfig
from arcs.critical.lagrangian import DualState
from arcs.critical.mask import MaskPolicy, MaskTrainResult, train_mask
from arcs.critical.perturbation import validate_perturbation
from arcs.finetune.callback import CriticalStateCallback
from arcs.finetune.models import AuxiliaryModels, warm_start
from arcs.games.base import Game
from arcs.methods.cs.settings import CSSettings
from arcs.methods.training import env_spec
from arcs.runs.folder import RunFolder, read_json, write_json
from arcs.train.attacker_env import EnvSpec
from arcs.train.policies import SingleAttacker, attacker_function
from arcs.train.ppo import save_attacker, train


@dataclass
class CSRun:
    """What every phase reads: the config, the resolved settings, the run folder and the game."""

    cfg: AttackConfig
    settings: CSSettings
    folder: RunFolder
    resume: bool
    reward: str
    label: str
    spec: EnvSpec
    game: Game
    c1: int
    c2: int
    init_from: tuple[Path, Path] | None = None  # the attacker pre-training starts from (None: a fresh one)

    @classmethod
    def create(cls, cfg: AttackConfig, settings: CSSettings, folder: RunFolder, resume: bool, reward: str,
               label: str, init_from: tuple[Path, Path] | None = None) -> CSRun:
        spec = env_spec(cfg, reward)
        game = spec.make_game()
        c1 = settings.c1 if settings.c1 is not None else game.critical_defaults.c1
        c2 = settings.c2 if settings.c2 is not None else game.critical_defaults.c2
        return cls(cfg, settings, folder, resume, reward, label, spec, game, c1, c2, init_from)

    @property
    def recording_spec(self) -> EnvSpec:
        """The env spec whose steps also report the victim's observation and action (for P~, pi~_O)."""
        return dataclasses.replace(self.spec, record_victim=True)

    def new_duals(self) -> DualState:
        s = self.settings
        return DualState(c1=self.c1, c2=self.c2, d1=s.d1, d2=s.d2, normalised=s.mask_normalised_penalty,
                         nu_max=s.mask_nu_max)

    @property
    def neutral_action(self) -> np.ndarray:
        """The attacker action that stands for "no influence" in R_ft's diagnostics: zero, or the first
        discrete action (IDLE in the highway games)."""
        space = self.game.attacker_action_space
        if isinstance(space, gym.spaces.Discrete):
            return np.asarray(space.start)
        box = cast(gym.spaces.Box, space)
        return np.clip(np.zeros(box.shape, dtype=np.float32), box.low, box.high)

    def attacker(self, files: AttackerFiles) -> SingleAttacker:
        """A saved attacker as a fast single-observation callable, acting as the evaluation has it act
        (greedy, or sampled with ``eval_deterministic: false``), so that the mask is trained and
        validated against the attacker that is scored."""
        return resolve_attacker(files.model, self.game, deterministic=self.cfg.eval_deterministic,
                                seed=self.cfg.eval_seed, norm=files.norm).single

    def live_attacker(self, model: Any) -> SingleAttacker:
        """The attacker being fine-tuned (a live model and its normaliser), acting as :meth:`attacker`'s do."""
        return attacker_function(model, model.get_env(), self.game.attacker_action_space,
                                 self.cfg.eval_deterministic, self.cfg.eval_seed)

    def phase(self, name: str) -> tuple[RunFolder, bool]:
        """The sub-folder of a phase and whether it is already complete."""
        path = self.folder.path / name
        if (path / "done.json").is_file():
            return RunFolder(path), True
        if (path / "config.json").is_file():
            return RunFolder(path), False
        return RunFolder.create(path, {**self.cfg.to_dict(), "phase": name}), False


@dataclass(frozen=True)
class AttackerFiles:
    """A phase's saved attacker."""

    model: Path
    norm: Path

    @classmethod
    def of(cls, folder: RunFolder) -> AttackerFiles:
        return cls(folder.path / "attacker.zip", folder.path / "vecnormalize.pkl")


@dataclass
class Pretrained:
    attacker: AttackerFiles
    models_path: Path  # P~ and pi~_O after pre-training and the warm start (pickled AuxiliaryModels)
    warm_start: dict[str, Any] | None


@dataclass
class InitialMask:
    result: MaskTrainResult
    folder: RunFolder


@dataclass(frozen=True)
class Gate:
    """Whether fine-tuning uses the mask: its validation against the pre-trained attacker."""

    validation: dict[str, Any]  # validate_perturbation's result (none, random, critical)
    margin: float | None  # the setting gate_margin (None: no gate)

    @property
    def critical(self) -> float:
        return float(self.validation["critical"]["victim_failure_rate"]["value"])

    @property
    def none(self) -> float:
        return float(self.validation["none"]["victim_failure_rate"]["value"])

    @property
    def open(self) -> bool:
        return self.margin is None or self.critical >= self.none + self.margin - 1e-12

    def message(self) -> str:
        rates = (f"perturbing the victim where the mask says fails it {self.critical:.3f} of episodes against "
                 f"{self.none:.3f} unperturbed")
        if self.margin is None:
            return f"no gate (gate_margin: null); {rates}"
        need = f"the {self.none + self.margin:.3f} needed (none + gate_margin {self.margin:g})"
        if self.open:
            return f"gate open: {rates}, at least {need}"
        return (f"gate closed: {rates}, short of {need}; the mask finds no states where the victim is fragile, "
                "so fine-tuning is plain training on the attack reward (the same steps)")

    def as_dict(self) -> dict[str, Any]:
        return {"open": self.open, "margin": self.margin, "critical": self.critical, "none": self.none,
                "message": self.message()}


@dataclass
class FineTuned:
    attacker: AttackerFiles
    mask: MaskTrainResult  # the mask re-fitted against the final attacker
    rows: list[dict[str, Any]]
    refits: int  # re-fits during fine-tuning, the final one included
    schedule: str  # what the budget allowed, in words


def _mark_done(phase: RunFolder, **info: Any) -> None:
    phase.write("done.json", info)
    phase.set_status("finished")


def pretrain(run: CSRun) -> Pretrained:
    """``pre/``: train the attacker on R for ``steps`` while P~ and pi~_O learn online; then warm-start
    both models on the last pre-training rollouts."""
    cfg, game, s = run.cfg, run.game, run.settings
    pre, done = run.phase("pre")
    models_path = pre.path / "aux_models.pkl"
    if not done:
        models = AuxiliaryModels(game.victim_observation_space.shape[0], game.victim_action_space,
                                 game.attacker_action_space, seed=cfg.seed)
        fit = CriticalStateCallback(models, None, shape=False, keep=s.warm_start_transitions)
        result = train(run.recording_spec, cfg.ppo, cfg.steps, cfg.seed, run=pre, resume=run.resume,
                       checkpoint_every=cfg.checkpoint_every, extra_callbacks=[fit], print_every=5,
                       label=f"[{run.label} pre] ", tb_name="pre", init_from=run.init_from)
        save_attacker(result, pre.path)
        warm = warm_start(models, fit.kept, max_epochs=s.warm_start_epochs, seed=cfg.seed) \
            if s.warm_start_epochs > 0 else None
        with open(models_path, "wb") as f:
            pickle.dump(models, f)
        pre.write("aux_fit.json", {"online": fit.rows, "warm_start": warm.as_dict() if warm else None})
        _mark_done(pre, timesteps=result.timesteps)
    fit_info = pre.read("aux_fit.json")
    warm_info = fit_info.get("warm_start") if isinstance(fit_info, dict) else None
    return Pretrained(AttackerFiles.of(pre), models_path, warm_info)


def _save_mask(res: MaskTrainResult, folder: Path, stem: str) -> None:
    res.policy.save(str(folder / stem))
    write_json(folder / f"{stem}_duals.json", {**res.duals.to_dict(), "rows": res.rows, "stopped": res.stopped,
                                                   "objective": res.objective})


def _load_mask(folder: Path, stem: str) -> MaskTrainResult:
    saved = read_json(folder / f"{stem}_duals.json")
    duals = DualState.from_dict(saved)
    return MaskTrainResult(MaskPolicy.load(str(folder / stem)), duals, list(saved["rows"]), saved["stopped"],
                           saved.get("objective", "failure"))  # run folders of earlier versions: the paper's


def train_initial_mask(run: CSRun, pre: Pretrained) -> InitialMask:
    """``mask/``: train pi_M against the pre-trained attacker (Theorem 2 penalties, real duals)."""
    cfg, s = run.cfg, run.settings
    mask_dir, done = run.phase("mask")
    if not done:
        mres = train_mask(run.spec, run.attacker(pre.attacker), run.new_duals(), cfg.ppo, s.mask(), seed=cfg.seed,
                          log=mask_dir.append_metrics, tensorboard=str(mask_dir.tensorboard))
        _save_mask(mres, mask_dir.path, "mask")
        _mark_done(mask_dir, mean_n=mres.final_mean_n(), updates=mres.updates, stopped=mres.stopped)
    return InitialMask(_load_mask(mask_dir.path, "mask"), mask_dir)


def gate(run: CSRun, pre: Pretrained, initial: InitialMask) -> Gate:
    """``mask/validation.json``: the initial mask validated against the pre-trained attacker (no, random and
    critical perturbation, ``validation_episodes`` on the evaluation's seeds); the report's first Table 2
    and the gate before fine-tuning."""
    path = initial.folder.path / "validation.json"
    if not path.is_file():
        write_json(path, validate_perturbation(run.spec, run.attacker(pre.attacker), initial.result.policy,
                                               run.settings.validation_episodes, seed=run.cfg.eval_seed))
    return Gate(read_json(path), run.settings.gate_margin)


def continue_plain(run: CSRun, pre: Pretrained) -> AttackerFiles:
    """``plain/``: continue the pre-trained attacker on R alone for ``finetune_steps`` (the same
    total budget as the CS attacker, so CS's gain is not just more training)."""
    cfg = run.cfg
    plain, done = run.phase("plain")
    if not done:
        assert run.settings.finetune_steps is not None
        result = train(run.spec, cfg.ppo, run.settings.finetune_steps, cfg.seed + 1, run=plain, resume=run.resume,
                       checkpoint_every=cfg.checkpoint_every, init_from=(pre.attacker.model, pre.attacker.norm),
                       print_every=5, label=f"[{run.label} plain] ", tb_name="plain")
        save_attacker(result, plain.path)
        _mark_done(plain, timesteps=result.timesteps)
    return AttackerFiles.of(plain)


def finetune(run: CSRun, pre: Pretrained, initial: InitialMask, plain: AttackerFiles, gate: Gate,
             say: Callable[[str], None] = print) -> FineTuned:
    """``cs/``: continue the pre-trained attacker on R + lambda * R_ft, re-fitting pi_M every K updates
    and once more against the final attacker, so the mask validated at the end is the final attacker's.
    With the gate closed the phase is the plain continuation (its files copied: the same training)."""
    cfg, s = run.cfg, run.settings
    ft, done = run.phase("cs")
    if not gate.open:
        return _gate_closed(run, initial, plain, gate, ft, done, say)
    schedule = s.schedule(cfg.ppo)
    plan = schedule.message() if s.finetune_mode == "rft" else \
        (f"fine-tuning: {schedule.updates} attacker updates on the attack reward alone, with critical-state "
         "resets; the mask re-fitted once, against the final attacker")
    if not done:
        say(f"[{run.label} cs] {plan}")
        with open(pre.models_path, "rb") as f:
            models = pickle.load(f)
        # a resumed phase continues from the mask of its last re-fit; re-fits train a copy read from disk,
        # so the initial mask (validated against the pre-trained attacker) is left as it was
        latest = _load_mask(ft.path, "mask_latest") if (ft.path / "mask_latest_duals.json").is_file() \
            else _load_mask(initial.folder.path, "mask")
        state: dict[str, Any] = {"result": latest, "refits": int(ft.read("refits.json")["refits"])
                 if (ft.path / "refits.json").is_file() else 0}

        def refit(model: Any):
            res = train_mask(run.spec, run.live_attacker(model), state["result"].duals, cfg.ppo, s.mask(), seed=cfg.seed + 2,
                             previous=state["result"],
                             log=lambda row: ft.append_jsonl("mask_refits.jsonl",
                                                             {**row, "refit": state["refits"] + 1}))
            state["result"] = res
            state["refits"] += 1
            _save_mask(res, ft.path, "mask_latest")
            ft.write("refits.json", {"refits": state["refits"], "attacker_timesteps": int(model.num_timesteps)})
            return res.policy.prob_perturb

        assert s.finetune_steps is not None
        if s.finetune_mode == "resets":
            spec, callbacks, rows = _reset_spec(run, pre, initial, ft, say), [], []
        else:
            cb = CriticalStateCallback(models, latest.policy.prob_perturb, lam=s.lam, clip=s.clip,
                                       refit_every=schedule.every, refit_mask=refit, shape=True,
                                       log=ft.append_metrics, form=s.rft, neutral_action=run.neutral_action)
            spec, callbacks, rows = run.recording_spec, [cb], cb.rows
        result = train(spec, cfg.ppo, s.finetune_steps, cfg.seed + 1, run=ft, resume=run.resume,
                       checkpoint_every=cfg.checkpoint_every, init_from=(pre.attacker.model, pre.attacker.norm),
                       extra_callbacks=callbacks, print_every=5, label=f"[{run.label} cs] ", tb_name="cs")
        save_attacker(result, ft.path)
        refit(result.model)  # the mask of the final validation is trained against the final attacker
        _save_mask(state["result"], ft.path, "mask_final")
        ft.write("finetune.json", rows)
        _mark_done(ft, timesteps=result.timesteps, refits=state["refits"], schedule=plan)
    info = ft.read("done.json")
    return FineTuned(AttackerFiles.of(ft), _load_mask(ft.path, "mask_final"), ft.read("finetune.json"),
                     int(info.get("refits", 0)), str(info.get("schedule", plan)))


def _gate_closed(run: CSRun, initial: InitialMask, plain: AttackerFiles, gate: Gate, ft: RunFolder, done: bool,
                 say: Callable[[str], None]) -> FineTuned:
    """``cs/`` when the gate is closed: the plain continuation's attacker, the initial mask as the final one."""
    plan = gate.message()
    if not done:
        say(f"[{run.label} cs] {plan}")
        for src in (plain.model, plain.norm):
            shutil.copyfile(src, ft.path / src.name)
        curve = plain.model.parent / "metrics.jsonl"  # the curve the report draws for this phase
        if curve.is_file():
            shutil.copyfile(curve, ft.path / curve.name)
        _save_mask(initial.result, ft.path, "mask_final")
        ft.write("finetune.json", [])
        _mark_done(ft, timesteps=int(read_json(plain.model.parent / "done.json")["timesteps"]), refits=0,
                   schedule=plan, gate=gate.as_dict())
    info = ft.read("done.json")
    return FineTuned(AttackerFiles.of(ft), _load_mask(ft.path, "mask_final"), [], 0, str(info.get("schedule", plan)))


def _reset_spec(run: CSRun, pre: Pretrained, initial: InitialMask, ft: RunFolder,
                say: Callable[[str], None]) -> EnvSpec:
    """``finetune_mode: resets``: the bank of the states the initial mask ranks most critical against the
    pre-trained attacker (``cs/critical_states.pkl``, kept for a resumed run), and the training spec whose
    episodes start from them with probability ``reset_share``; R alone (no R_ft)."""
    from arcs.train.resets import ResetBank, collect_bank

    s, path = run.settings, ft.path / "critical_states.pkl"
    if not path.is_file():
        env = run.spec.make(seed=run.cfg.seed + 3)
        try:
            bank = collect_bank(env, run.attacker(pre.attacker), initial.result.policy.prob_perturb,
                                s.reset_episodes, s.reset_bank_size, seed=run.cfg.seed + 3)
        finally:
            env.close()
        bank.save(path)
        ft.write("critical_states.json", {"states": len(bank.scores), "episodes": s.reset_episodes,
                                          "score_max": max(bank.scores), "score_min": min(bank.scores),
                                          "share": s.reset_share})
    bank = ResetBank.load(path)
    say(f"[{run.label} cs] critical-state resets: {len(bank.scores)} states (the mask's perturbation probability "
        f"{min(bank.scores):.3f}-{max(bank.scores):.3f}), {s.reset_share:.0%} of fine-tuning episodes start "
        "from one; the attack reward alone")
    return dataclasses.replace(run.spec, reset_bank=str(path), reset_share=s.reset_share)
