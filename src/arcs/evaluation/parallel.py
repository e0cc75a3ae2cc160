"""Evaluation over the machine's cores: episodes in fixed chunks, the chunks spread over processes.

The episodes of an evaluation are cut into chunks of :data:`CHUNK` (episode
``k`` is still seeded ``seed + k``); each chunk is an ordinary lock-step
:func:`~arcs.evaluation.evaluate.evaluate` with a policy built for it (a random
reference is seeded by the chunk's first episode).  A chunk's result depends only
on its episodes, so the merged result is the same on one core or sixteen.  The
first chunk runs here; when what is left would take long enough to pay for
starting processes, the other chunks run in a pool of ``spawn``ed workers, one per
usable core.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.evaluation.evaluate import EvalResult, evaluate
from arcs.evaluation.references import reference_policy
from arcs.games.base import AttackerPolicy
from arcs.train.attacker_env import EnvSpec

CHUNK = 50  # episodes per chunk
POOL_START_S = 3.0  # about what starting a worker process costs (interpreter, torch, the game's imports)

PolicyRecipe = Callable[[int], AttackerPolicy]  # the policy for the chunk that starts at this episode


@dataclass(frozen=True)
class ModelRecipe:
    """A saved stable-baselines3 attacker (picklable: each worker loads it)."""

    model_path: Path
    norm_path: Path | None
    deterministic: bool = True

    def __call__(self, start: int) -> AttackerPolicy:
        from arcs.train.policies import sb3_policy
        from arcs.train.ppo import load_attacker

        model, vecnorm = load_attacker(self.model_path, self.norm_path)
        return sb3_policy(model, vecnorm, self.deterministic)


@dataclass(frozen=True)
class ReferenceRecipe:
    """A reference attacker by name, playing in ``spec`` (its own spec: see ``reference_spec``)."""

    name: str
    spec: EnvSpec

    def __call__(self, start: int) -> AttackerPolicy:
        return reference_policy(self.name, self.spec, seed=start)


@dataclass(frozen=True)
class ReadyRecipe:
    """A policy that is already built (not picklable, e.g. a scripted player): chunks run here."""

    policy: AttackerPolicy

    def __call__(self, start: int) -> AttackerPolicy:
        return self.policy


def chunks(episodes: int) -> list[tuple[int, int]]:
    """``(first episode, episode count)`` of each chunk."""
    return [(s, min(CHUNK, episodes - s)) for s in range(0, episodes, CHUNK)]


def _chunk(spec: EnvSpec, recipe: PolicyRecipe, start: int, n: int, seed: int) -> EvalResult:
    import torch

    torch.set_num_threads(1)
    return evaluate(spec, recipe(start), n, seed + start)


def merge(parts: list[EvalResult], seed: int) -> EvalResult:
    """One result from the results of consecutive chunks."""
    n = sum(p.episodes for p in parts)
    reasons: dict[str, int] = {}
    for p in parts:
        for k, v in p.reasons.items():
            reasons[k] = reasons.get(k, 0) + v
    return EvalResult(
        episodes=n, attacker_wins=sum(p.attacker_wins for p in parts), victim_wins=sum(p.victim_wins for p in parts),
        ties=sum(p.ties for p in parts), attacker_crashes=sum(p.attacker_crashes for p in parts),
        mean_length=sum(p.mean_length * p.episodes for p in parts) / n,
        mean_game_reward=sum(p.mean_game_reward * p.episodes for p in parts) / n, seed=seed, reasons=reasons)


def evaluate_chunked(spec: EnvSpec, recipe: PolicyRecipe, episodes: int, seed: int,
                     workers: int | None = None) -> EvalResult:
    """Evaluate ``episodes`` episodes in chunks (see the module docstring); ``workers`` caps the processes
    (None: the usable cores; 1: everything here)."""
    from arcs.runs.progress import progress
    from arcs.train.shards import usable_cores

    todo = chunks(episodes)
    with progress(episodes, f"evaluating on {spec.game}") as advance:
        t0 = time.perf_counter()
        parts = [_chunk(spec, recipe, *todo[0], seed)]
        advance(todo[0][1])
        rest = todo[1:]
        workers = usable_cores() if workers is None else max(1, workers)
        left_s = (time.perf_counter() - t0) * len(rest)
        if rest and workers > 1 and not isinstance(recipe, ReadyRecipe) and left_s > 2 * POOL_START_S:
            import multiprocessing as mp

            from arcs.train.shards import one_blas_thread

            one_blas_thread()  # inherited by the workers
            with ProcessPoolExecutor(max_workers=min(workers, len(rest)),
                                     mp_context=mp.get_context("spawn")) as pool:
                for part in pool.map(_chunk, *zip(*[(spec, recipe, s, n, seed) for s, n in rest], strict=True)):
                    parts.append(part)
                    advance(part.episodes)
        else:
            for s, n in rest:
                parts.append(_chunk(spec, recipe, s, n, seed))
                advance(n)
    return merge(parts, seed)


def recipe_of(model_path: Path | None, norm_path: Path | None, deterministic: bool,
              policy: AttackerPolicy | None = None) -> Any:
    """The recipe of an attacker given as saved files, or as a ready policy."""
    if model_path is not None:
        return ModelRecipe(Path(model_path), Path(norm_path) if norm_path is not None else None, deterministic)
    assert policy is not None
    return ReadyRecipe(policy)
