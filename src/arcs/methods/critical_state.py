"""The CS methods: pre-train on a reward, then fine-tune with critical states (Algorithm 1, 12-19).

``baseline1cs`` / ``baseline2cs`` / ``arcs`` share one pipeline, in phases, each
in a sub-folder of the run folder (so a killed run resumes at the phase and
checkpoint it reached):

1. ``pre/``: train the attacker on R for ``steps`` while P~ and pi~_O learn online;
2. ``mask/``: train pi_M against the pre-trained attacker (Theorem 2 penalties, real duals);
3. ``plain/``: continue the pre-trained attacker on R alone for ``finetune_steps``
   (the same total budget as the CS attacker, so CS's gain is not just more training);
4. ``cs/``: continue it on R + lambda * R_ft for ``finetune_steps``, re-optimising pi_M
   every K attacker updates;
5. evaluation of pre / plain / cs (and the references), perturbation validation
   of the final mask against the final attacker, and ``report.md`` with plots.

Method-specific settings live in ``AttackConfig.extra`` (defaults below).
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.critical.lagrangian import DualState
from arcs.critical.mask import MaskPolicy, MaskTrainResult, train_mask
from arcs.critical.validate import validate
from arcs.finetune.callback import CriticalStateCallback
from arcs.finetune.models import AuxiliaryModels
from arcs.methods.registry import register_method
from arcs.methods.training import env_spec, evaluate_with_references
from arcs.runs.folder import RunFolder
from arcs.train.attacker_env import EnvSpec
from arcs.train.policies import attacker_function
from arcs.train.ppo import load_attacker, save_attacker, train


@dataclass
class CSSettings:
    """Settings of critical-state fine-tuning (the paper's defaults; bounds from the game)."""

    finetune_steps: int
    mask_steps: int
    mask_refit_steps: int
    lam: float = 0.3
    refit_every: int = 10  # K: re-optimise pi_M every K attacker updates
    c1: int | None = None
    c2: int | None = None
    d1: float = 5.0
    d2: float = 5.0
    clip: float = 5.0
    validation_episodes: int = 200

    @classmethod
    def from_config(cls, cfg: AttackConfig) -> CSSettings:
        extra = dict(cfg.extra)
        known = set(cls.__dataclass_fields__)
        cs = {k: v for k, v in extra.items() if k in known}
        # Budgets default to fractions of the pre-training budget (the paper gives none).
        cs.setdefault("finetune_steps", max(cfg.steps // 2, 1))
        cs.setdefault("mask_steps", max(cfg.steps // 2, 1))
        cs.setdefault("mask_refit_steps", max(cfg.steps // 5, 1))
        return cls(**cs)


def _phase(folder: RunFolder, name: str, cfg: AttackConfig) -> tuple[RunFolder, bool]:
    """The sub-folder of a phase and whether it is already complete."""
    path = folder.path / name
    if (path / "done.json").is_file():
        return RunFolder(path), True
    if (path / "config.json").is_file():
        return RunFolder(path), False
    return RunFolder.create(path, {**cfg.to_dict(), "phase": name}), False


def _mark_done(phase: RunFolder, **info: Any) -> None:
    phase.write("done.json", info)
    phase.set_status("finished")


def run_cs_pipeline(cfg: AttackConfig, folder: RunFolder, resume: bool, reward: str,
                    label: str) -> dict[str, Any]:
    """Pre-train on ``reward``, fine-tune with critical states, compare with plain training; report."""
    cs = CSSettings.from_config(cfg)
    spec = env_spec(cfg, reward)
    rec_spec = EnvSpec(spec.game, spec.victim, spec.reward, spec.victim_stochastic, spec.game_kwargs,
                       record_victim=True)
    game = spec.make_game()
    c1 = cs.c1 if cs.c1 is not None else game.critical_defaults.c1
    c2 = cs.c2 if cs.c2 is not None else game.critical_defaults.c2
    models_path = folder.path / "pre" / "aux_models.pkl"

    # 1. pre-training (P~ and pi~_O learn from the same rollouts)
    pre, done = _phase(folder, "pre", cfg)
    if not done:
        models = AuxiliaryModels(game.victim_observation_space.shape[0], game.victim_action_space,
                                 game.attacker_action_space, seed=cfg.seed)
        fit = CriticalStateCallback(models, None, shape=False)
        result = train(rec_spec, cfg.ppo, cfg.steps, cfg.seed, run=pre, resume=resume,
                       checkpoint_every=cfg.checkpoint_every, extra_callbacks=[fit], print_every=5,
                       label=f"[{label} pre] ", tb_name="pre")
        save_attacker(result, pre.path)
        with open(models_path, "wb") as f:
            pickle.dump(models, f)
        pre.write("aux_fit.json", fit.rows)
        _mark_done(pre, timesteps=result.timesteps)
    pre_model, pre_norm = pre.path / "attacker.zip", pre.path / "vecnormalize.pkl"

    # 2. the mask against the pre-trained attacker
    mask_dir, done = _phase(folder, "mask", cfg)
    duals = DualState(c1=c1, c2=c2, d1=cs.d1, d2=cs.d2)
    if not done:
        m, vn = load_attacker(pre_model, pre_norm)
        att = attacker_function(m, vn, game.attacker_action_space)
        mres = train_mask(spec, att, cs.mask_steps, duals, cfg.ppo, seed=cfg.seed,
                          log=mask_dir.append_metrics)
        mres.policy.save(str(mask_dir.path / "mask"))
        mask_dir.write("duals.json", {"nu1": duals.nu1, "nu2": duals.nu2, "c1": c1, "c2": c2,
                                      "history": duals.history})
        _mark_done(mask_dir, mean_n=mres.final_mean_n())
    mask = MaskPolicy.load(str(mask_dir.path / "mask"))
    saved = mask_dir.read("duals.json")
    duals.nu1, duals.nu2, duals.history = saved["nu1"], saved["nu2"], list(saved["history"])
    mask_state = {"result": MaskTrainResult(mask, duals, mask_dir.metrics())}

    # 3. plain continuation (same total budget, no R_ft)
    plain, done = _phase(folder, "plain", cfg)
    if not done:
        result = train(spec, cfg.ppo, cs.finetune_steps, cfg.seed + 1, run=plain, resume=resume,
                       checkpoint_every=cfg.checkpoint_every, init_from=(pre_model, pre_norm),
                       print_every=5, label=f"[{label} plain] ", tb_name="plain")
        save_attacker(result, plain.path)
        _mark_done(plain, timesteps=result.timesteps)

    # 4. critical-state fine-tuning
    ft, done = _phase(folder, "cs", cfg)
    if not done:
        with open(models_path, "rb") as f:
            models = pickle.load(f)

        def refit(model: Any):
            vecnorm = model.get_env()
            att = attacker_function(model, vecnorm, game.attacker_action_space)
            res = train_mask(spec, att, cs.mask_refit_steps, mask_state["result"].duals, cfg.ppo,
                             seed=cfg.seed + 2, previous=mask_state["result"],
                             log=lambda row: ft.append_jsonl("mask_refits.jsonl", row))
            mask_state["result"] = res
            return res.policy.prob_perturb

        cb = CriticalStateCallback(models, mask.prob_perturb, lam=cs.lam, clip=cs.clip,
                                   refit_every=cs.refit_every, refit_mask=refit, shape=True)
        result = train(rec_spec, cfg.ppo, cs.finetune_steps, cfg.seed + 1, run=ft, resume=resume,
                       checkpoint_every=cfg.checkpoint_every, init_from=(pre_model, pre_norm),
                       extra_callbacks=[cb], print_every=5, label=f"[{label} cs] ", tb_name="cs")
        save_attacker(result, ft.path)
        mask_state["result"].policy.save(str(ft.path / "mask_final"))
        ft.write("finetune.json", cb.rows)
        _mark_done(ft, timesteps=result.timesteps)

    # 5. evaluation, validation, report
    summary_path = folder.path / "eval.json"
    if summary_path.is_file():
        return folder.read("eval.json")
    evals = {
        "pre": evaluate_with_references(cfg, pre_model, pre_norm),
        "plain": evaluate_with_references(cfg, plain.path / "attacker.zip", plain.path / "vecnormalize.pkl", ()),
        "cs": evaluate_with_references(cfg, ft.path / "attacker.zip", ft.path / "vecnormalize.pkl", ()),
    }
    final_mask_stem = ft.path / "mask_final"
    final_mask = MaskPolicy.load(str(final_mask_stem)) if Path(f"{final_mask_stem}.zip").is_file() else mask
    m, vn = load_attacker(ft.path / "attacker.zip", ft.path / "vecnormalize.pkl")
    table2 = validate(spec, attacker_function(m, vn, game.attacker_action_space), final_mask,
                      cs.validation_episodes, seed=cfg.eval_seed + 40_000)
    results = dict(evals["pre"]["results"])
    results[f"{label} ({cfg.steps} steps)"] = results.pop("attacker")
    total = cfg.steps + cs.finetune_steps
    results[f"{label} ({total} steps)"] = evals["plain"]["results"]["attacker"]
    results[f"{label}CS ({total} steps)"] = evals["cs"]["results"]["attacker"]
    mask_rows = [r for r in mask_dir.metrics() if r.get("episodes")]
    summary = {
        "method": cfg.method, "reward": reward, "victim": evals["pre"]["victim"], "episodes": cfg.eval_episodes,
        "pretrain_steps": cfg.steps, "finetune_steps": cs.finetune_steps, "results": results,
        "cs_minus_plain": results[f"{label}CS ({total} steps)"]["success_rate"]["value"]
        - results[f"{label} ({total} steps)"]["success_rate"]["value"],
        "labels": {"pre": f"{label} ({cfg.steps} steps)", "plain": f"{label} ({total} steps)",
                   "cs": f"{label}CS ({total} steps)"},
        "mask": {"c1": c1, "c2": c2, "d1": cs.d1, "d2": cs.d2,
                 "final_mean_n": float(sum(r["mean_n"] for r in mask_rows[-3:]) / max(len(mask_rows[-3:]), 1))
                 if mask_rows else None,
                 "nu1": duals.nu1, "nu2": duals.nu2},
        "perturbation_validation": table2,
        "timesteps": total,
    }
    if reward.startswith("file:"):
        summary["selected_reward"] = reward[len("file:"):]
    folder.write("eval.json", summary)
    from arcs.methods.report import write_report

    write_report(folder, summary, label)
    return summary


def cs_method(base_reward: str, label: str):
    def run(cfg: AttackConfig, folder: RunFolder, resume: bool) -> dict[str, Any]:
        return run_cs_pipeline(cfg, folder, resume, cfg.reward or base_reward, label)

    return run


register_method("baseline1cs", "Baseline1 pre-training, then critical-state fine-tuning",
                cs_method("sparse", "Baseline1"))
register_method("baseline2cs", "Baseline2 pre-training, then critical-state fine-tuning",
                cs_method("guo", "Baseline2"))
