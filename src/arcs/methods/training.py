"""Train an attacker on one reward into a run folder, save it and evaluate it with references."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.evaluation.cache import cached_result, reference_key
from arcs.evaluation.evaluate import EvalResult
from arcs.evaluation.parallel import ReferenceRecipe, evaluate_chunked, recipe_of
from arcs.evaluation.references import reference_spec, references_for
from arcs.games.base import AttackerPolicy
from arcs.runs.folder import RunFolder
from arcs.runs.timings import timed
from arcs.train.attacker_env import EnvSpec
from arcs.train.milestones import Milestones, evaluate_pending
from arcs.train.ppo import RewardFactory, TrainResult, save_attacker, train


def env_spec(cfg: AttackConfig, reward: str) -> EnvSpec:
    return EnvSpec(game=cfg.game, victim=cfg.victim, reward=reward, victim_stochastic=cfg.victim_stochastic,
                   game_kwargs=dict(cfg.game_kwargs))


def train_and_save(cfg: AttackConfig, run: RunFolder, resume: bool, reward: str,
                   reward_factory: RewardFactory | None = None, **train_kwargs: Any) -> TrainResult:
    """Train on ``reward`` for ``cfg.steps`` (resuming if asked) and save ``attacker.zip``; its time is the
    run's ``train`` phase (milestone evaluations included)."""
    with timed(run.path, "train"):
        spec = env_spec(cfg, reward)
        callbacks = list(train_kwargs.pop("extra_callbacks", ()))
        if cfg.eval_at:
            def evaluate(model: Path, norm: Path | None) -> dict[str, Any]:
                return evaluate_with_references(cfg, model, norm, references=())

            evaluate_pending(run.path, evaluate)
            callbacks.append(Milestones(run.path, cfg.eval_at, cfg.steps, evaluate))
        result = train(spec, cfg.ppo, cfg.steps, cfg.seed, run=run, resume=resume,
                       checkpoint_every=cfg.checkpoint_every, reward_factory=reward_factory,
                       print_every=train_kwargs.pop("print_every", 5), extra_callbacks=callbacks, **train_kwargs)
        save_attacker(result, run.path)
    return result


def evaluate_with_references(cfg: AttackConfig, model_path: Path | None, norm_path: Path | None,
                             references: tuple[str, ...] | None = None,
                             policy: tuple[str, AttackerPolicy] | None = None) -> dict[str, Any]:
    """Success of the trained attacker and of the reference attackers, same episodes and seeds.

    ``references=None`` means every reference the game supports (zero, random, and e.g.
    the benign car of the highway games).  ``policy`` = (label, batched policy)
    evaluates a policy that is not a saved model (e.g. ``scripted:NAME``) as the attacker.
    """
    spec = env_spec(cfg, "game")
    supported = references_for(spec.make_game())
    if references is None:
        references = supported
    for name in references:
        if name not in supported:
            raise ArcsError(f"game {cfg.game} has no reference attacker {name!r}; it has: {', '.join(supported)}")
    out: dict[str, Any] = {"episodes": cfg.eval_episodes, "eval_seed": cfg.eval_seed,
                           "victim": cfg.victim or spec.make_game().default_victim,
                           "eval_deterministic": cfg.eval_deterministic}
    results: dict[str, EvalResult] = {}
    workers = cfg.eval_workers or None
    if model_path is not None or policy is not None:
        if policy is not None and model_path is None:
            out["attacker"] = policy[0]
        recipe = recipe_of(model_path, norm_path, cfg.eval_deterministic, policy[1] if policy else None)
        results["attacker"] = evaluate_chunked(spec, recipe, cfg.eval_episodes, cfg.eval_seed, workers)
    cached: dict[str, bool] = {}
    for name in references:
        ref = reference_spec(name, spec)
        results[name], cached[name] = cached_result(
            reference_key(ref, name, cfg.eval_episodes, cfg.eval_seed),
            partial(evaluate_chunked, ref, ReferenceRecipe(name, ref), cfg.eval_episodes, cfg.eval_seed, workers))
    out["results"] = {k: v.as_dict() for k, v in results.items()}
    out["references"] = list(references)
    if references:
        out["references_from_cache"] = cached  # identical to a replay (see arcs.evaluation.cache)
    if "attacker" in results:
        att = results["attacker"].success
        out["beats_references"] = {
            k: bool(att.low > results[k].success.high) for k in references
        }
    return out
