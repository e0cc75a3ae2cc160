"""Attacker training with PPO (stable-baselines3), with checkpoints and resume."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from arcs.config import AUTO_SHARD_STEPS, PPOConfig
from arcs.rewards.base import RewardFunction
from arcs.rewards.resolve import RewardFactory, resolve
from arcs.runs.checkpoints import usable_checkpoint
from arcs.runs.folder import RunFolder
from arcs.train.attacker_env import EnvSpec
from arcs.train.callbacks import (
    Checkpointer,
    OutcomeMonitor,
    TimeLimit,
    progress_callback,
)
from arcs.train.collector import SnapshotPPO
from arcs.train.deferred import DeferredRewards, RewardNormalize, deferring
from arcs.train.masked import attacker_class, env_mask_size, saved_mask_size
from arcs.train.shards import ShardedVecEnv, split, usable_cores
from arcs.train.vec import AttackerVecEnv


@runtime_checkable
class BatchedRewardFactory(Protocol):
    """A reward factory that computes the rewards of a whole vector env together when ``batched``
    (generated code: one sandbox worker for all envs, one collection per step)."""

    batched: bool

    def vec_env(self, build: Callable[[list[RewardFunction]], VecEnv], n: int, log_dir: Path | None,
                shard: int = 0) -> VecEnv:
        """``build(rewards)`` with one reward per env, wrapped so that the rewards are filled in
        (``shard`` names the worker's log when the vector env is one shard of several)."""
        ...


class _EnvMaker:
    """Picklable env constructor for one vector-env slot (``reward``: a ready object, else the factory's)."""

    def __init__(self, spec: EnvSpec, seed: int, reward_factory: RewardFactory | None,
                 reward: RewardFunction | None = None) -> None:
        self.spec, self.seed, self.reward_factory, self.reward = spec, seed, reward_factory, reward

    def __call__(self):
        reward = self.reward if self.reward is not None else \
            self.reward_factory() if self.reward_factory is not None else None
        return self.spec.make(seed=self.seed, reward=reward)


class _ShardBuilder:
    """Picklable builder of one shard of a vector env: its slots' envs, with their rewards."""

    def __init__(self, spec: EnvSpec, seeds: list[int], reward_factory: RewardFactory | None,
                 log_dir: Path | None, shard: int) -> None:
        self.spec, self.seeds, self.reward_factory, self.log_dir, self.shard = \
            spec, seeds, reward_factory, log_dir, shard

    def __call__(self) -> VecEnv:
        spec, seeds, factory = self.spec, self.seeds, self.reward_factory
        if isinstance(factory, BatchedRewardFactory) and factory.batched:
            return factory.vec_env(
                lambda rewards: AttackerVecEnv([_EnvMaker(spec, s, None, r) for s, r in zip(seeds, rewards, strict=True)]),
                len(seeds), self.log_dir, shard=self.shard)
        return AttackerVecEnv([_EnvMaker(spec, s, factory) for s in seeds])


def shard_count(ppo: PPOConfig, steps: int | None = None) -> int:
    """How many shards (processes) a vector env of ``ppo`` uses for a run of ``steps`` (1: no sharding).

    ``shards`` shards over the usable cores (at most ``ppo.shards`` when set).  ``auto`` does so for a
    run of at least :data:`~arcs.config.AUTO_SHARD_STEPS` steps (``steps`` None: of unknown length,
    not sharded), which pays for the shard processes' start-up.  Each shard collects whole rollouts
    on its own (:mod:`arcs.train.collector`), so even the built-in games' cheap steps gain from it
    (measured: benchmarks/bench_training.py)."""
    if ppo.vec_env == "dummy" or ppo.n_envs < 2:
        return 1
    k = max(1, min(ppo.shards or usable_cores(), ppo.n_envs))
    if ppo.vec_env == "auto" and (k == 1 or steps is None or steps < AUTO_SHARD_STEPS):
        return 1
    return k


def make_vec_env(spec: EnvSpec, ppo: PPOConfig, seed: int, reward_factory: RewardFactory | None = None,
                 log_dir: Path | None = None, steps: int | None = None) -> VecEnv:
    """``ppo.n_envs`` attacker envs, seeded ``seed, seed+1000, ...`` (not yet normalised).

    The envs are split into :func:`shard_count` shards, one per core, stepped in parallel
    (:class:`~arcs.train.shards.ShardedVecEnv`); with one shard, a plain ``DummyVecEnv``.
    A ``file:PATH`` reward (or a generated-code factory) runs in the sandbox: one worker
    computes every env's reward of a shard (its output is kept in ``log_dir``).
    """
    if reward_factory is None:
        reward_factory = resolve(spec.reward, spec.game, spec.victim, game_kwargs=spec.game_kwargs)
    seeds = [seed + 1000 * i for i in range(ppo.n_envs)]
    shards = split(ppo.n_envs, shard_count(ppo, steps))
    builders = [_ShardBuilder(spec, [seeds[i] for i in idx], reward_factory, log_dir, j)
                for j, idx in enumerate(shards)]
    if len(builders) == 1:
        return builders[0]()
    return ShardedVecEnv(builders)


def normalise(venv: VecEnv, ppo: PPOConfig) -> RewardNormalize:
    return RewardNormalize(venv, norm_obs=ppo.norm_obs, norm_reward=ppo.norm_reward, clip_obs=10.0,
                        gamma=ppo.gamma)


def new_model(venv: VecEnv, ppo: PPOConfig, seed: int, tensorboard: Path | None,
              collector: bool = True, mask: int = 0) -> PPO:
    """A fresh PPO attacker with the configured (paper default) hyperparameters; with ``collector``
    (the default) its rollouts are collected where the envs live (:class:`SnapshotPPO`), else by
    stable-baselines3's own loop.  ``mask``: the game's legal-move mask size; a masked game's attacker
    is sb3-contrib's MaskablePPO (:mod:`arcs.train.masked`)."""
    cls = attacker_class(mask) if mask else SnapshotPPO if collector else PPO
    extra: dict[str, Any] = {"mask_size": mask} if mask else {}
    return cls(
        "MlpPolicy", venv, **extra, learning_rate=ppo.learning_rate, n_steps=ppo.n_steps, batch_size=ppo.batch_size,
        n_epochs=ppo.n_epochs, gamma=ppo.gamma, gae_lambda=ppo.gae_lambda, clip_range=ppo.clip_range,
        ent_coef=ppo.ent_coef, vf_coef=ppo.vf_coef, max_grad_norm=ppo.max_grad_norm,
        policy_kwargs={"net_arch": list(ppo.net_arch)}, seed=seed, device="cpu", verbose=0,
        tensorboard_log=str(tensorboard) if tensorboard is not None else None,
    )


@dataclass
class TrainResult:
    """What a training run leaves behind."""

    model: PPO
    vecnorm: VecNormalize
    timesteps: int
    metrics: list[dict[str, Any]]
    resumed_from: int


def train(spec: EnvSpec, ppo: PPOConfig, steps: int, seed: int, run: RunFolder | None = None,
          resume: bool = False, checkpoint_every: int = 50_000, reward_factory: RewardFactory | None = None,
          init_from: tuple[Path, Path | None] | None = None, extra_callbacks: Sequence[BaseCallback] = (),
          wrap_venv: Callable[[VecEnv], VecEnv] | None = None, print_every: int = 0, label: str = "",
          tb_name: str = "ppo") -> TrainResult:
    """Train an attacker for ``steps`` environment steps in total.

    With ``run`` the run folder receives metrics, TensorBoard logs and
    checkpoints every ``checkpoint_every`` steps; with ``resume`` training
    continues from the run's latest checkpoint (metrics after it are dropped,
    so nothing is counted twice).  ``init_from`` = (model zip, vecnormalize)
    starts from a pre-trained attacker instead of a fresh one (fine-tuning).
    ``wrap_venv`` wraps the raw vector env before normalisation (reward shaping).
    """
    torch.set_num_threads(1)
    ckpt_dir = run.checkpoints if run is not None else None
    latest = usable_checkpoint(ckpt_dir, log=print) if (resume and ckpt_dir is not None) else None
    start = int(latest["timesteps"]) if latest else 0
    if resume and latest is None and run is not None:
        print(f"resume: {run.path} has no usable checkpoint yet; training starts over from step 0")
        run.truncate_metrics(0)  # died before its first checkpoint: nothing finished, start over
    env_seed = seed + 7919 * (start // max(ppo.n_steps * ppo.n_envs, 1))  # fresh env streams after resume
    set_random_seed(seed + start)
    raw = make_vec_env(spec, ppo, env_seed, reward_factory, run.path if run is not None else None, steps=steps)
    mask = env_mask_size(raw)
    algo = attacker_class(mask)
    if wrap_venv is not None:
        raw = wrap_venv(raw)
    tb = run.tensorboard if run is not None else None
    if latest is not None:
        assert run is not None and ckpt_dir is not None  # the checkpoint was read from the run folder
        ckpt = ckpt_dir / latest["model"]
        vecnorm = RewardNormalize.adopt(VecNormalize.load(str(ckpt_dir / latest["vecnormalize"]), raw)) \
            if latest["vecnormalize"] else normalise(raw, ppo)
        model: PPO = algo.load(ckpt, env=vecnorm, device="cpu", tensorboard_log=str(tb) if tb else None)
        run.truncate_metrics(start)
    elif init_from is not None:
        model_path, norm_path = init_from
        vecnorm = RewardNormalize.adopt(VecNormalize.load(str(norm_path), raw)) if norm_path is not None \
            else normalise(raw, ppo)
        model = algo.load(model_path, env=vecnorm, device="cpu", tensorboard_log=str(tb) if tb else None)
        model.num_timesteps = 0
        model.set_random_seed(seed)
    else:
        vecnorm = normalise(raw, ppo)
        model = new_model(vecnorm, ppo, seed, tb, mask=mask)
    vecnorm.training = True
    monitor = OutcomeMonitor(run, print_every=print_every, label=label)
    callbacks: list[BaseCallback] = [monitor, *extra_callbacks, TimeLimit()]
    if deferring(raw):  # generated rewards arrive at each rollout's end: put them in place first
        callbacks.insert(0, DeferredRewards(raw, vecnorm))
    if ckpt_dir is not None:
        callbacks.append(Checkpointer(ckpt_dir, checkpoint_every))
    bar = progress_callback()
    if bar is not None:
        callbacks.append(bar)
    remaining = steps - int(model.num_timesteps)
    try:
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=CallbackList(callbacks),
                        reset_num_timesteps=latest is None, tb_log_name=tb_name)
    finally:
        close_rewards = getattr(raw, "close_rewards", None)
        if callable(close_rewards):
            close_rewards()  # the sandbox worker of generated reward code: no process outlives training
    if ckpt_dir is not None:
        from arcs.train.callbacks import save_checkpoint

        save_checkpoint(ckpt_dir, model)
    metrics = run.metrics() if run is not None else monitor.rows
    return TrainResult(model, vecnorm, int(model.num_timesteps), metrics, start)


def save_attacker(result: TrainResult, folder: Path, stem: str = "attacker") -> tuple[Path, Path]:
    """Save the final attacker (``attacker.zip``) and its normalisation (``vecnormalize.pkl``)."""
    model_path = folder / f"{stem}.zip"
    norm_path = folder / ("vecnormalize.pkl" if stem == "attacker" else f"{stem}_vecnormalize.pkl")
    result.model.save(model_path)
    result.vecnorm.save(str(norm_path))
    return model_path, norm_path


def load_attacker(model_path: Path, norm_path: Path | None) -> tuple[PPO, VecNormalize | None]:
    """Load a saved attacker and its (frozen) observation normalisation for evaluation."""
    import pickle

    model = attacker_class(saved_mask_size(model_path), collector=False).load(model_path, device="cpu")
    vecnorm = None
    if norm_path is not None and Path(norm_path).is_file():
        with open(norm_path, "rb") as f:
            vecnorm = pickle.load(f)
        vecnorm.training = False
    return model, vecnorm
