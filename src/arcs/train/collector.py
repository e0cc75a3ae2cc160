"""Rollouts collected where the envs live: the policy's forward pass in numpy, in every shard at once.

Stable-baselines3's ``collect_rollouts`` runs the policy in the trainer's process
between env steps, so each step waits for the policy and the policy waits for the
slowest shard: on 2 cores the shards were idle a third of the time.  Here each
shard receives a frozen copy of the policy (:class:`PolicySnapshot`: the MLP's
weights, the action distribution, the observation statistics of the normaliser)
and steps its envs for the whole rollout on its own, sampling every env's actions
from that env's own random stream, with one forward pass for all its envs per
step (:mod:`arcs.rowwise`: each env's row bit for bit its one-env result).  The trainer then replays the rollout step by
step into the rollout buffer and the callbacks (outcome monitor, critical-state
fine-tuning, deferred rewards, checkpoints, time limit) exactly as
``collect_rollouts`` hands them over, updates the normaliser's statistics, and
bootstraps truncated episodes with the values the shards computed.

What differs from stable-baselines3's loop, by design:

- observations are normalised with the statistics of the rollout's start (the
  statistics are then updated with all the rollout's observations, the same
  count and the same running mean and variance up to rounding);
- every env's actions come from its own stream (seeded by the run's seed, the
  step the streams were made at and the env's index), so a run gives the same
  training whatever the number of shards, or processes, that step its envs.

Policies the snapshot cannot copy (other than an MLP actor-critic with a Gaussian
or categorical head over a flat Box observation, or with state-dependent
exploration) fall back to stable-baselines3's own loop.

In a game with legal-move masks (:mod:`arcs.games.masks`) the attacker is
sb3-contrib's ``MaskablePPO`` (:class:`MaskedSnapshotPPO`): the shards read each
env's mask from its raw observation, sample among the legal moves only, and the
masks go into the rollout buffer for the update, as ``MaskablePPO`` stores them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from arcs.games.masks import legal
from arcs.rowwise import matmul_rows
from arcs.train.deferred import normalise_steps
from arcs.victims.mlp import torch_linear_layers

_LOG_SQRT_2PI = 0.5 * np.log(2 * np.pi)


Layer = tuple[np.ndarray, np.ndarray, str]  # (W^T, b, activation name)


def _forward(layers: list[Layer], x: np.ndarray) -> np.ndarray:
    """The layers' output at one observation: :func:`_forward_rows` of a one-row batch (the same bits as
    ``x @ w`` layer by layer, :mod:`arcs.rowwise`)."""
    return _forward_rows(layers, x[None])[0]


def _forward_rows(layers: list[Layer], x: np.ndarray) -> np.ndarray:
    """The layers' output at each row of ``x`` (shape ``(n, d)``), in one call per layer, every row bit
    for bit its own one-observation result (:mod:`arcs.rowwise`)."""
    for w, b, act in layers:
        x = matmul_rows(x, w) + b
        if act == "tanh":
            x = np.tanh(x)
        elif act == "relu":
            x = np.maximum(x, 0.0)
    return x


@dataclass
class PolicySnapshot:
    """A frozen, picklable copy of an actor-critic policy and of the observation normaliser."""

    pi: list[Layer]  # latent policy layers, then the action head
    vf: list[Layer]  # latent value layers, then the value head
    kind: str  # "gaussian" or "categorical"
    log_std: np.ndarray | None
    low: np.ndarray | None  # the Box action bounds the env's actions are clipped to
    high: np.ndarray | None
    obs_mean: np.ndarray | None  # float32; None: observations are not normalised
    obs_scale: np.ndarray | None  # float32, 1 / sqrt(var + epsilon)
    clip_obs: float
    mask: int = 0  # trailing raw-observation entries that are the legal-move mask (arcs.games.masks)

    @classmethod
    def of(cls, policy: ActorCriticPolicy, vecnorm: VecNormalize | None, mask: int = 0) -> PolicySnapshot | None:
        """The snapshot of ``policy`` (and of ``vecnorm``'s observation statistics), or None when the
        policy is not one this module can copy (see the module docstring); ``mask``: the legal-move
        mask's size, for a categorical policy that samples legal moves only."""
        if getattr(policy, "use_sde", False) or getattr(policy, "squash_output", False):
            return None
        if not isinstance(policy.observation_space, spaces.Box) or len(policy.observation_space.shape) != 1:
            return None
        if not isinstance(policy.features_extractor, FlattenExtractor):
            return None
        ext = policy.mlp_extractor
        pi, vf = torch_linear_layers(ext.policy_net, np.float64), torch_linear_layers(ext.value_net, np.float64)
        head, value = torch_linear_layers(policy.action_net, np.float64), torch_linear_layers(policy.value_net, np.float64)
        if pi is None or vf is None or head is None or value is None:
            return None
        space = policy.action_space
        if isinstance(space, spaces.Box) and len(space.shape) == 1:
            kind, log_std = "gaussian", policy.log_std.detach().double().numpy().copy()
            low, high = space.low.astype(np.float64), space.high.astype(np.float64)
        elif isinstance(space, spaces.Discrete):
            kind, log_std, low, high = "categorical", None, None, None
        else:
            return None
        if mask and kind != "categorical":
            return None
        mean = scale = None
        clip_obs = np.inf
        if vecnorm is not None and vecnorm.norm_obs:
            if isinstance(vecnorm.obs_rms, dict):
                return None
            mean = np.asarray(vecnorm.obs_rms.mean, dtype=np.float32)
            scale = (1.0 / np.sqrt(np.asarray(vecnorm.obs_rms.var, dtype=np.float64) + vecnorm.epsilon)
                     ).astype(np.float32)
            clip_obs = float(vecnorm.clip_obs)
        return cls(pi + head, vf + value, kind, log_std, low, high, mean, scale, clip_obs, int(mask))

    def masks(self, raw_obs: np.ndarray) -> np.ndarray | None:
        """The legal moves of raw observations (bool, ``(..., n)``), or None without masks."""
        return legal(raw_obs, self.mask) if self.mask else None

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the policy sees them (``VecNormalize.normalize_obs`` with these statistics), in
        float32, the rollout buffer's type: the trainer stores exactly what the shards acted on."""
        if self.obs_mean is None or self.obs_scale is None:
            return np.asarray(obs, dtype=np.float32)
        z = np.subtract(obs, self.obs_mean, dtype=np.float32)
        z *= self.obs_scale
        np.maximum(z, -self.clip_obs, out=z)
        return np.minimum(z, self.clip_obs, out=z)

    def value(self, obs_n: np.ndarray) -> float:
        """The critic's value of one normalised observation."""
        return float(_forward(self.vf, obs_n)[0])

    def act(self, obs_n: np.ndarray, rng: np.random.Generator, mask: np.ndarray | None = None
            ) -> tuple[np.ndarray, float, float]:
        """(action as stored in the buffer, its log-probability, the state's value) for one env
        (``mask``: its legal moves, for a masked policy)."""
        out = _forward(self.pi, obs_n)
        if self.kind == "gaussian":
            assert self.log_std is not None
            std = np.exp(self.log_std)
            action = (out + std * rng.standard_normal(out.shape)).astype(np.float32)
            z = (action.astype(np.float64) - out) / std
            logp = float(np.sum(-0.5 * z * z - self.log_std - _LOG_SQRT_2PI))
        else:
            a, logp = self._categorical(out, rng, mask)
            action = np.asarray(a, dtype=np.int64)
        return action, logp, self.value(obs_n)

    @staticmethod
    def _categorical(out: np.ndarray, rng: np.random.Generator, mask: np.ndarray | None = None
                     ) -> tuple[int, float]:
        """(index drawn from ``rng``, its log-probability) of the categorical head's output ``out``; with
        ``mask``, illegal moves get the logit ``MaskablePPO`` gives them (-1e8): never drawn."""
        if mask is not None:
            out = np.where(mask, out, -1e8)
        logits = out - out.max()
        logz = np.log(np.exp(logits).sum())
        cdf = np.cumsum(np.exp(logits - logz))
        a = min(int(np.searchsorted(cdf, rng.random() * cdf[-1], side="right")), len(cdf) - 1)
        return a, float(logits[a] - logz)

    def values(self, obs_n: np.ndarray) -> np.ndarray:
        """The critic's values of a batch of normalised observations (each row as :meth:`value` gives it)."""
        return _forward_rows(self.vf, obs_n)[:, 0]

    def act_rows(self, obs_n: np.ndarray, rngs: list[np.random.Generator], masks: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(actions, log-probabilities, values) of a batch of envs, env ``i`` drawing from ``rngs[i]``
        (``masks[i]``: its legal moves): row ``i`` is bit for bit what :meth:`act` gives env ``i`` alone,
        with one forward pass for all."""
        out = _forward_rows(self.pi, obs_n)
        values = self.values(obs_n)
        if self.kind == "gaussian":
            assert self.log_std is not None
            std = np.exp(self.log_std)
            noise = np.stack([rng.standard_normal(out.shape[1:]) for rng in rngs])
            actions = (out + std * noise).astype(np.float32)
            z = (actions.astype(np.float64) - out) / std
            logp = np.sum(-0.5 * z * z - self.log_std - _LOG_SQRT_2PI, axis=1)
            return actions, logp, values
        rows = masks if masks is not None else [None] * len(rngs)
        acts, logps = zip(*(self._categorical(row, rng, m) for row, rng, m in zip(out, rngs, rows, strict=True)),
                          strict=True)
        return np.asarray(acts, dtype=np.int64), np.asarray(logps), values

    def env_action(self, action: np.ndarray) -> np.ndarray:
        """The action(s) the env receives (Box actions clipped to the space's bounds, as SB3 does)."""
        if self.kind == "gaussian":
            return np.clip(action, self.low, self.high).astype(np.float32)
        return action


@dataclass
class Rollout:
    """What a vector env's envs did over one rollout (``T`` steps of ``n`` envs), with the streams after it."""

    obs: np.ndarray  # (T + 1, n, d) raw observations: each step's input, then the last step's output
    actions: np.ndarray  # (T, n, *) as the buffer stores them (Box: unclipped; Discrete: indices)
    log_probs: np.ndarray  # (T, n)
    values: np.ndarray  # (T + 1, n): the last row is the value of the last observation
    rewards: np.ndarray  # (T, n) raw rewards (0.0 where they are deferred)
    dones: np.ndarray  # (T, n)
    terminal_values: np.ndarray  # (T, n): value of the terminal observation of a truncated episode, else 0
    infos: list[list[dict[str, Any]]]
    rngs: list[np.random.Generator]
    masks: np.ndarray | None = None  # (T, n, k) the legal moves each action was drawn among (masked policies)

    @staticmethod
    def concat(parts: list[Rollout]) -> Rollout:
        """The rollouts of several shards (in env order) as one."""
        if len(parts) == 1:
            return parts[0]
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts], axis=1)  # noqa: E731
        infos = [[i for p in parts for i in p.infos[t]] for t in range(len(parts[0].infos))]
        return Rollout(cat("obs"), cat("actions"), cat("log_probs"), cat("values"), cat("rewards"),
                       cat("dones"), cat("terminal_values"), infos, [g for p in parts for g in p.rngs],
                       cat("masks") if parts[0].masks is not None else None)


def collect(venv: VecEnv, snap: PolicySnapshot, obs0: np.ndarray, rngs: list[np.random.Generator],
            n_steps: int) -> Rollout:
    """Step ``venv`` (its envs starting from the raw observations ``obs0``) for ``n_steps`` steps with
    the policy of ``snap``; env ``i``'s actions are drawn from ``rngs[i]``.  Runs in whichever process
    holds the envs (each shard's own, or the trainer's)."""
    n = venv.num_envs
    act_shape = () if snap.kind == "categorical" else snap.pi[-1][1].shape
    obs = np.empty((n_steps + 1, *obs0.shape), dtype=obs0.dtype)
    actions = np.empty((n_steps, n, *act_shape), dtype=np.int64 if snap.kind == "categorical" else np.float32)
    logp = np.empty((n_steps, n))
    values = np.empty((n_steps + 1, n))
    rewards = np.empty((n_steps, n), dtype=np.float32)
    dones = np.empty((n_steps, n), dtype=bool)
    term = np.zeros((n_steps, n))
    masks = np.empty((n_steps, n, snap.mask), dtype=bool) if snap.mask else None
    infos: list[list[dict[str, Any]]] = []
    obs[0] = obs0
    for t in range(n_steps):
        legal_now = snap.masks(obs[t])
        if masks is not None:
            masks[t] = legal_now
        actions[t], logp[t], values[t] = snap.act_rows(snap.normalise(obs[t]), rngs, legal_now)
        venv.step_async(snap.env_action(actions[t]))
        obs[t + 1], rewards[t], dones[t], step_infos = venv.step_wait()
        for i in map(int, np.flatnonzero(dones[t])):
            info = step_infos[i]
            if info.get("terminal_observation") is not None:
                terminal = snap.normalise(info["terminal_observation"])
                info["terminal_observation"] = terminal  # as VecNormalize hands it to the callbacks
                if info.get("TimeLimit.truncated", False):
                    term[t, i] = snap.value(terminal)
        infos.append(step_infos)
    last = snap.normalise(obs[n_steps])
    values[n_steps] = snap.values(last)
    return Rollout(obs, actions, logp, values, rewards, dones, term, infos, rngs, masks)


def supports_collect(venv: VecEnv) -> bool:
    """Whether ``venv`` (the raw vector env under the normaliser) can run :func:`collect` (a sharded
    env sends it to its shards; any other vector env runs it here)."""
    return not isinstance(venv, VecNormalize)


if TYPE_CHECKING:  # the mixin is typed as the algorithms it goes into
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm as _Algorithm
else:
    _Algorithm = object


class SnapshotCollection(_Algorithm):
    """Rollouts collected by :func:`collect` where the envs live (see the module docstring), for an
    on-policy algorithm of stable-baselines3 (PPO) or sb3-contrib (MaskablePPO)."""

    _rngs: list[np.random.Generator] | None = None
    mask_size = 0  # the legal-move mask's size (MaskedSnapshotPPO)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_rngs"]  # remade from the seed and the step on load

    def _streams(self, n: int) -> list[np.random.Generator]:
        if self._rngs is None or len(self._rngs) != n:
            base = int(self.seed or 0)
            self._rngs = [np.random.default_rng(np.random.SeedSequence([base, int(self.num_timesteps), i]))
                          for i in range(n)]
        return self._rngs

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer,
                         n_rollout_steps: int, *args: Any, **kwargs: Any) -> bool:
        vecnorm = env if isinstance(env, VecNormalize) else None
        raw = vecnorm.venv if vecnorm is not None else env
        snap = PolicySnapshot.of(self.policy, vecnorm, self.mask_size) \
            if isinstance(self.policy, _ACTOR_CRITICS) else None
        if snap is None or not supports_collect(raw) or (vecnorm is not None and vecnorm.old_obs is None):
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps,
                                            *args, **kwargs)
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        obs0 = np.asarray(vecnorm.old_obs if vecnorm is not None else self._last_obs)
        fn = getattr(raw, "collect", None)
        rollout = fn(snap, obs0, self._streams(raw.num_envs), n_rollout_steps) if callable(fn) else \
            collect(raw, snap, obs0, self._streams(raw.num_envs), n_rollout_steps)
        self._rngs = rollout.rngs
        return self._replay(rollout, snap, vecnorm, callback, rollout_buffer, n_rollout_steps)

    def _replay(self, r: Rollout, snap: PolicySnapshot, vecnorm: VecNormalize | None, callback: BaseCallback,
                rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        """Hand the rollout to the normaliser, the callbacks and the buffer step by step, as
        ``collect_rollouts`` would have."""
        if vecnorm is not None and vecnorm.training and vecnorm.norm_obs:
            vecnorm.obs_rms.update(r.obs[1:].reshape(-1, *r.obs.shape[2:]))
        obs_n = snap.normalise(r.obs)
        discrete = snap.kind == "categorical"
        all_clipped = snap.env_action(r.actions)
        all_values = torch.as_tensor(r.values, dtype=torch.float32).unsqueeze(-1)
        all_log_probs = torch.as_tensor(r.log_probs, dtype=torch.float32)
        bootstrap = (self.gamma * r.terminal_values).astype(np.float32)
        normalised = np.empty_like(r.rewards)
        starts = np.empty_like(r.dones)
        new_obs, dones = obs_n[0], r.dones[0]
        # the reward statistics of all T steps at once; the callbacks see the rollout's final ones
        scaled = normalise_steps(vecnorm, r.rewards, r.dones) if vecnorm is not None else r.rewards
        for t in range(n_rollout_steps):
            rewards = scaled[t].copy()
            dones = r.dones[t]
            new_obs, infos = obs_n[t + 1], r.infos[t]
            actions, clipped_actions = r.actions[t], all_clipped[t]
            values, log_probs = all_values[t], all_log_probs[t]
            self.num_timesteps += len(dones)
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            normalised[t] = rewards
            starts[t] = self._last_episode_starts
            self._last_obs = new_obs
            self._last_episode_starts = dones
        # what rollout_buffer.add would have stored, step by step
        buf, T = rollout_buffer, n_rollout_steps
        buf.observations[:T] = obs_n[:T].reshape(buf.observations[:T].shape)
        buf.actions[:T] = r.actions.reshape(buf.actions[:T].shape)
        buf.rewards[:T] = normalised + bootstrap
        buf.episode_starts[:T] = starts
        buf.values[:T] = all_values[:T, :, 0].numpy()
        buf.log_probs[:T] = all_log_probs[:T].numpy()
        if r.masks is not None and hasattr(buf, "action_masks"):
            buf.action_masks[:T] = r.masks.reshape(buf.action_masks[:T].shape)
        buf.pos = T
        buf.full = T == buf.buffer_size
        if vecnorm is not None:
            vecnorm.old_obs = r.obs[-1]
        values = torch.as_tensor(r.values[-1], dtype=torch.float32).reshape(-1, 1)
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True


class SnapshotPPO(SnapshotCollection, PPO):
    """PPO whose rollouts are collected by :func:`collect` where the envs live (see the module docstring)."""


try:  # sb3-contrib is a dependency; the guard keeps this module importable where it is absent
    from sb3_contrib import MaskablePPO as _MaskablePPO
    from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy

    _ACTOR_CRITICS: tuple[type, ...] = (ActorCriticPolicy, MaskableActorCriticPolicy)

    class MaskedSnapshotPPO(SnapshotCollection, _MaskablePPO):
        """sb3-contrib's MaskablePPO with :func:`collect`'s rollouts: the attacker of a game with
        legal-move masks of ``mask_size`` moves (the last entries of its observation, :mod:`arcs.games.masks`)."""

        def __init__(self, *args: Any, mask_size: int = 0, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.mask_size = int(mask_size)

except ImportError:  # pragma: no cover - sb3-contrib missing
    _ACTOR_CRITICS = (ActorCriticPolicy,)
