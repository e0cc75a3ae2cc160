"""The phases of the CS pipeline, each owning one sub-folder of the run folder.

``pre/`` -> ``mask/`` -> ``plain/`` -> ``cs/`` -> evaluation (``eval.json``,
``report.md`` at the top).  A phase whose folder holds ``done.json`` is finished
and is only read back, so a killed run resumes at the phase and checkpoint it
reached.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.critical.lagrangian import DualState
from arcs.critical.mask import MaskPolicy, MaskTrainResult, train_mask
from arcs.finetune.callback import CriticalStateCallback
from arcs.finetune.models import AuxiliaryModels
from arcs.games.base import Game
from arcs.methods.cs.settings import CSSettings
from arcs.methods.training import env_spec
from arcs.runs.folder import RunFolder
from arcs.train.attacker_env import EnvSpec
from arcs.train.policies import SingleAttacker, attacker_function
from arcs.train.ppo import load_attacker, save_attacker, train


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

    @classmethod
    def create(cls, cfg: AttackConfig, settings: CSSettings, folder: RunFolder, resume: bool, reward: str,
               label: str) -> CSRun:
        spec = env_spec(cfg, reward)
        game = spec.make_game()
        c1 = settings.c1 if settings.c1 is not None else game.critical_defaults.c1
        c2 = settings.c2 if settings.c2 is not None else game.critical_defaults.c2
        return cls(cfg, settings, folder, resume, reward, label, spec, game, c1, c2)

    @property
    def recording_spec(self) -> EnvSpec:
        """The env spec whose steps also report the victim's observation and action (for P~, pi~_O)."""
        s = self.spec
        return EnvSpec(s.game, s.victim, s.reward, s.victim_stochastic, s.game_kwargs, record_victim=True)

    def new_duals(self) -> DualState:
        return DualState(c1=self.c1, c2=self.c2, d1=self.settings.d1, d2=self.settings.d2)

    def attacker(self, files: AttackerFiles) -> SingleAttacker:
        """A saved attacker as a fast single-observation callable."""
        m, vn = load_attacker(files.model, files.norm)
        return attacker_function(m, vn, self.game.attacker_action_space)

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
    models_path: Path  # P~ and pi~_O after pre-training (pickled AuxiliaryModels)


@dataclass
class InitialMask:
    result: MaskTrainResult
    folder: RunFolder


@dataclass
class FineTuned:
    attacker: AttackerFiles
    mask: MaskPolicy  # the mask trained against the final attacker (or the initial one if never refit)
    rows: list[dict[str, Any]]


def _mark_done(phase: RunFolder, **info: Any) -> None:
    phase.write("done.json", info)
    phase.set_status("finished")


def pretrain(run: CSRun) -> Pretrained:
    """``pre/``: train the attacker on R for ``steps`` while P~ and pi~_O learn online."""
    cfg, game = run.cfg, run.game
    pre, done = run.phase("pre")
    models_path = pre.path / "aux_models.pkl"
    if not done:
        models = AuxiliaryModels(game.victim_observation_space.shape[0], game.victim_action_space,
                                 game.attacker_action_space, seed=cfg.seed)
        fit = CriticalStateCallback(models, None, shape=False)
        result = train(run.recording_spec, cfg.ppo, cfg.steps, cfg.seed, run=pre, resume=run.resume,
                       checkpoint_every=cfg.checkpoint_every, extra_callbacks=[fit], print_every=5,
                       label=f"[{run.label} pre] ", tb_name="pre")
        save_attacker(result, pre.path)
        with open(models_path, "wb") as f:
            pickle.dump(models, f)
        pre.write("aux_fit.json", fit.rows)
        _mark_done(pre, timesteps=result.timesteps)
    return Pretrained(AttackerFiles.of(pre), models_path)


def train_initial_mask(run: CSRun, pre: Pretrained) -> InitialMask:
    """``mask/``: train pi_M against the pre-trained attacker (Theorem 2 penalties, real duals)."""
    cfg, s = run.cfg, run.settings
    mask_dir, done = run.phase("mask")
    duals = run.new_duals()
    if not done:
        assert s.mask_steps is not None
        mres = train_mask(run.spec, run.attacker(pre.attacker), s.mask_steps, duals, cfg.ppo, seed=cfg.seed,
                          log=mask_dir.append_metrics)
        mres.policy.save(str(mask_dir.path / "mask"))
        mask_dir.write("duals.json", {"nu1": duals.nu1, "nu2": duals.nu2, "c1": run.c1, "c2": run.c2,
                                      "history": duals.history})
        _mark_done(mask_dir, mean_n=mres.final_mean_n())
    mask = MaskPolicy.load(str(mask_dir.path / "mask"))
    saved = mask_dir.read("duals.json")
    duals.nu1, duals.nu2, duals.history = saved["nu1"], saved["nu2"], list(saved["history"])
    return InitialMask(MaskTrainResult(mask, duals, mask_dir.metrics()), mask_dir)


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


def finetune(run: CSRun, pre: Pretrained, initial: InitialMask) -> FineTuned:
    """``cs/``: continue the pre-trained attacker on R + lambda * R_ft, re-optimising pi_M every K updates."""
    cfg, s, game = run.cfg, run.settings, run.game
    ft, done = run.phase("cs")
    final_stem = ft.path / "mask_final"
    if not done:
        with open(pre.models_path, "rb") as f:
            models = pickle.load(f)
        state = {"result": initial.result}

        def refit(model: Any):
            vecnorm = model.get_env()
            att = attacker_function(model, vecnorm, game.attacker_action_space)
            assert s.mask_refit_steps is not None
            res = train_mask(run.spec, att, s.mask_refit_steps, state["result"].duals, cfg.ppo,
                             seed=cfg.seed + 2, previous=state["result"],
                             log=lambda row: ft.append_jsonl("mask_refits.jsonl", row))
            state["result"] = res
            return res.policy.prob_perturb

        cb = CriticalStateCallback(models, initial.result.policy.prob_perturb, lam=s.lam, clip=s.clip,
                                   refit_every=s.refit_every, refit_mask=refit, shape=True)
        assert s.finetune_steps is not None
        result = train(run.recording_spec, cfg.ppo, s.finetune_steps, cfg.seed + 1, run=ft, resume=run.resume,
                       checkpoint_every=cfg.checkpoint_every, init_from=(pre.attacker.model, pre.attacker.norm),
                       extra_callbacks=[cb], print_every=5, label=f"[{run.label} cs] ", tb_name="cs")
        save_attacker(result, ft.path)
        state["result"].policy.save(str(final_stem))
        ft.write("finetune.json", cb.rows)
        _mark_done(ft, timesteps=result.timesteps)
    mask = MaskPolicy.load(str(final_stem)) if Path(f"{final_stem}.zip").is_file() else initial.result.policy
    return FineTuned(AttackerFiles.of(ft), mask, ft.read("finetune.json"))
