"""The two auxiliary models of fine-tuning, trained online with L2 (squared-error) losses.

- transition model P~(O_o^t, A_o^t, A_a^t) -> O_o^{t+1}: the victim's next observation;
- victim-policy estimator pi~_O(O_o) -> A_o: the victim's action.

Inputs are standardised with running statistics; P~ predicts the change of the
observation and adds it back (the same function, easier to learn).  Discrete
actions are one-hot encoded.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import gymnasium as gym
import numpy as np
import torch
from torch import nn


def action_features(space: gym.spaces.Space, actions: np.ndarray) -> np.ndarray:
    """Actions as float features: clipped Box values, or one-hot rows for Discrete."""
    if isinstance(space, gym.spaces.Discrete):
        idx = np.asarray(actions, dtype=np.int64).reshape(-1) - space.start
        return np.eye(space.n, dtype=np.float32)[idx]
    a = np.asarray(actions, dtype=np.float32).reshape(len(actions), -1)
    box = cast(gym.spaces.Box, space)
    return np.clip(a, box.low, box.high).astype(np.float32)


def action_dim(space: gym.spaces.Space) -> int:
    if isinstance(space, gym.spaces.Discrete):
        return int(space.n)
    assert space.shape is not None, f"{space} has no shape"
    return int(np.prod(space.shape))


class _Standardiser:
    """Running mean / variance of a feature vector (parallel Welford updates)."""

    def __init__(self, dim: int) -> None:
        self.mean = np.zeros(dim)
        self.var = np.ones(dim)
        self.count = 1e-4

    def update(self, x: np.ndarray) -> None:
        m, v, n = x.mean(axis=0), x.var(axis=0), len(x)
        delta, total = m - self.mean, self.count + n
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + v * n + delta**2 * self.count * n / total) / total
        self.count = total

    def __call__(self, x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor((x - self.mean) / np.sqrt(self.var + 1e-8), dtype=torch.float32)


def _mlp(inp: int, out: int, hidden: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(inp, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, out))


@dataclass
class FitStats:
    transition_loss: float
    policy_loss: float
    transition_baseline: float  # loss of predicting "no change" / the mean action: what learning must beat
    policy_baseline: float


class AuxiliaryModels:
    """P~ and pi~_O with their optimisers; ``fit`` on a batch, ``predict_*`` for the reward."""

    def __init__(self, obs_dim: int, victim_space: gym.spaces.Space, attacker_space: gym.spaces.Space,
                 hidden: int = 128, lr: float = 1e-3, seed: int = 0) -> None:
        torch.manual_seed(seed)
        self.victim_space, self.attacker_space = victim_space, attacker_space
        da, db = action_dim(victim_space), action_dim(attacker_space)
        self.transition = _mlp(obs_dim + da + db, obs_dim, hidden)
        self.policy = _mlp(obs_dim, da, hidden)
        self.t_opt = torch.optim.Adam(self.transition.parameters(), lr=lr)
        self.p_opt = torch.optim.Adam(self.policy.parameters(), lr=lr)
        self.in_norm = _Standardiser(obs_dim + da + db)
        self.obs_norm = _Standardiser(obs_dim)
        self.delta_scale: np.ndarray | None = None  # fixed from the first batch

    def _transition_in(self, obs: np.ndarray, va: np.ndarray, aa: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, action_features(self.victim_space, va),
                               action_features(self.attacker_space, aa)], axis=1)

    def predict_next_obs(self, obs: np.ndarray, victim_action: np.ndarray, attacker_action: np.ndarray) -> np.ndarray:
        """P~(O_o^t, A_o^t, A_a^t)."""
        x = self.in_norm(self._transition_in(obs, victim_action, attacker_action))
        with torch.no_grad():
            d = self.transition(x).numpy()
        return obs + d * (self.delta_scale if self.delta_scale is not None else 1.0)

    def predict_victim_action(self, obs: np.ndarray) -> np.ndarray:
        """pi~_O(O_o) (for discrete victims: the predicted one-hot vector)."""
        with torch.no_grad():
            return self.policy(self.obs_norm(obs)).numpy()

    def fit(self, obs: np.ndarray, victim_action: np.ndarray, attacker_action: np.ndarray,
            next_obs: np.ndarray, epochs: int = 2, batch: int = 256) -> FitStats:
        """A few epochs of Adam on the squared errors of both models over this batch."""
        xin = self._transition_in(obs, victim_action, attacker_action)
        self.in_norm.update(xin)
        self.obs_norm.update(obs)
        delta = next_obs - obs
        if self.delta_scale is None:
            self.delta_scale = delta.std(axis=0) + 1e-6
        x = self.in_norm(xin)
        y = torch.as_tensor(delta / self.delta_scale, dtype=torch.float32)
        o = self.obs_norm(obs)
        target = torch.as_tensor(action_features(self.victim_space, victim_action))
        n = len(obs)
        g = torch.Generator().manual_seed(int(n))
        for _ in range(epochs):
            perm = torch.randperm(n, generator=g)
            for k in range(0, n, batch):
                idx = perm[k:k + batch]
                loss = ((self.transition(x[idx]) - y[idx]) ** 2).sum(dim=1).mean()
                self.t_opt.zero_grad()
                loss.backward()
                self.t_opt.step()
                ploss = ((self.policy(o[idx]) - target[idx]) ** 2).sum(dim=1).mean()
                self.p_opt.zero_grad()
                ploss.backward()
                self.p_opt.step()
        return self.evaluate(obs, victim_action, attacker_action, next_obs)

    def evaluate(self, obs: np.ndarray, victim_action: np.ndarray, attacker_action: np.ndarray,
                 next_obs: np.ndarray) -> FitStats:
        """Mean squared errors of both models next to those of constant predictors."""
        pred = self.predict_next_obs(obs, victim_action, attacker_action)
        t_loss = float(((pred - next_obs) ** 2).sum(axis=1).mean())
        t_base = float(((next_obs - next_obs.mean(axis=0)) ** 2).sum(axis=1).mean())
        target = action_features(self.victim_space, victim_action)
        p_loss = float(((self.predict_victim_action(obs) - target) ** 2).sum(axis=1).mean())
        p_base = float(((target - target.mean(axis=0)) ** 2).sum(axis=1).mean())
        return FitStats(t_loss, p_loss, t_base, p_base)


@dataclass
class WarmStart:
    """What the warm start did: transitions used, epochs run, held-out losses before and after."""

    transitions: int
    epochs: int
    before: FitStats
    after: FitStats

    def as_dict(self) -> dict[str, object]:
        from dataclasses import asdict

        return {"transitions": self.transitions, "epochs": self.epochs, "held_out_before": asdict(self.before),
                "held_out_after": asdict(self.after)}


def warm_start(models: AuxiliaryModels, batches: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
               max_epochs: int = 30, patience: int = 3, holdout: float = 0.1, seed: int = 0) -> WarmStart | None:
    """Fit P~ and pi~_O on the pre-training rollouts until the held-out loss stops improving.

    Online fitting during pre-training sees each rollout for two epochs only;
    fine-tuning reads dO as "the deviation the attacker's action causes", which
    only holds once P~ is fitted well, so before fine-tuning both models train
    on the kept transitions (the last ones of pre-training), a random tenth
    held out, for at most ``max_epochs`` epochs with early stopping.
    """
    if not batches:
        return None
    vo, va, aa, vn = (np.concatenate([b[k] for b in batches]) for k in range(4))
    n = len(vo)
    idx = np.random.default_rng(seed).permutation(n)
    n_val = max(1, int(holdout * n))
    val, tr = idx[:n_val], idx[n_val:]

    def score(s: FitStats) -> float:
        return s.transition_loss / max(s.transition_baseline, 1e-12) + s.policy_loss / max(s.policy_baseline, 1e-12)

    before = models.evaluate(vo[val], va[val], aa[val], vn[val])
    best, since, epochs = score(before), 0, 0
    for _ in range(max_epochs):
        models.fit(vo[tr], va[tr], aa[tr], vn[tr], epochs=1)
        epochs += 1
        now = score(models.evaluate(vo[val], va[val], aa[val], vn[val]))
        if now < best - 1e-4:
            best, since = now, 0
        else:
            since += 1
            if since >= patience:
                break
    return WarmStart(n, epochs, before, models.evaluate(vo[val], va[val], aa[val], vn[val]))
