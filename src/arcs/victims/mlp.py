"""A numpy multilayer-perceptron policy: the fast inference path for exported victims.

The file format (``.npz``) holds ``W0, b0, ..., Wk, bk`` (hidden layers then the
action head), ``activation`` ('tanh' or 'relu'), observation normalisation as
stable-baselines3's VecNormalize applies it (``obs_mean``, ``obs_var``,
``obs_clip``, ``obs_eps``), ``log_std`` of the Gaussian action noise, the
action bounds and a ``meta`` JSON string (how it was trained, measured win rates).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Hashable, Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.rowwise import matmul_rows

_ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0)}


class MLPPolicy:
    """Deterministic mean action and Gaussian sampling of an exported MLP policy."""

    def __init__(self, weights: list[tuple[np.ndarray, np.ndarray]], activation: str,
                 obs_mean: np.ndarray, obs_var: np.ndarray, obs_clip: float, obs_eps: float,
                 log_std: np.ndarray, action_low: np.ndarray, action_high: np.ndarray,
                 meta: dict[str, Any] | None = None) -> None:
        if activation not in _ACTIVATIONS:
            raise ArcsError(f"unknown activation {activation!r} (use tanh or relu)")
        self.weights = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in weights]
        self.act_fn = _ACTIVATIONS[activation]
        self.activation = activation
        self.obs_mean = np.asarray(obs_mean, np.float64)
        self.obs_scale = 1.0 / np.sqrt(np.asarray(obs_var, np.float64) + obs_eps)
        self.obs_var = np.asarray(obs_var, np.float64)
        self.obs_clip = float(obs_clip)
        self.obs_eps = float(obs_eps)
        self.std = np.exp(np.asarray(log_std, np.float64))
        self.log_std = np.asarray(log_std, np.float64)
        self.low = np.asarray(action_low, np.float64)
        self.high = np.asarray(action_high, np.float64)
        self.meta = meta or {}
        self.obs_dim = self.weights[0][0].shape[0]
        self.action_dim = self.weights[-1][0].shape[1]

    def mean(self, obs: np.ndarray) -> np.ndarray:
        """The policy's mean action (before clipping) at one observation or a batch (a batch in BLAS's
        matrix-product order: see :meth:`mean_rows`)."""
        return self._forward(obs, np.matmul)

    def mean_rows(self, obs: np.ndarray) -> np.ndarray:
        """:meth:`mean` of each row of a batch ``(n, obs_dim)``, each row bit for bit its one-observation
        result (:mod:`arcs.rowwise`; ``mean`` of a batch sums in BLAS's matrix order instead)."""
        return self._forward(obs, matmul_rows)

    def _forward(self, obs: np.ndarray, mm: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
        x = np.clip((np.asarray(obs, np.float64) - self.obs_mean) * self.obs_scale, -self.obs_clip, self.obs_clip)
        *hidden, (w_out, b_out) = self.weights
        for w, b in hidden:
            x = self.act_fn(mm(x, w) + b)
        return mm(x, w_out) + b_out

    @cached_property
    def fingerprint(self) -> str:
        """A digest of everything that decides the policy's actions (equal digests: the same policy)."""
        h = hashlib.sha256(f"{self.activation} {self.obs_clip!r}".encode())
        for a in (*(x for wb in self.weights for x in wb), self.obs_mean, self.obs_scale, self.std, self.low,
                  self.high):
            h.update(repr(a.shape).encode())
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()

    def action(self, obs: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Clipped action: the mean, or a Gaussian sample around it when ``rng`` is given."""
        a = self.mean(obs)
        if rng is not None:
            a = a + self.std * rng.standard_normal(a.shape)
        return np.clip(a, self.low, self.high).astype(np.float32)

    # -- files -------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        arrays: dict[str, Any] = {}
        for k, (w, b) in enumerate(self.weights):
            arrays[f"W{k}"], arrays[f"b{k}"] = w.astype(np.float32), b.astype(np.float32)
        np.savez_compressed(
            path, activation=np.array(self.activation), obs_mean=self.obs_mean, obs_var=self.obs_var,
            obs_clip=np.array(self.obs_clip), obs_eps=np.array(self.obs_eps), log_std=self.log_std,
            action_low=self.low, action_high=self.high, meta=np.array(json.dumps(self.meta)), **arrays,
        )

    @classmethod
    def load(cls, path: str | Path) -> MLPPolicy:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                n = sum(1 for k in z.files if k.startswith("W"))
                if n == 0:
                    raise KeyError("W0")
                weights = [(z[f"W{k}"], z[f"b{k}"]) for k in range(n)]
                return cls(weights, str(z["activation"]), z["obs_mean"], z["obs_var"],
                           float(z["obs_clip"]), float(z["obs_eps"]), z["log_std"],
                           z["action_low"], z["action_high"], json.loads(str(z["meta"])))
        except FileNotFoundError:
            raise ArcsError(f"victim file {path} does not exist") from None
        except (KeyError, ValueError, OSError) as exc:
            raise ArcsError(f"{path} is not an arcs MLP victim file ({exc}); re-export it with "
                            "scripts/train_builtin_victims.py") from None


class MLPVictim:
    """A victim backed by an :class:`MLPPolicy` (deterministic by default)."""

    def __init__(self, policy: MLPPolicy, name: str, stochastic: bool = False, seed: int | None = None) -> None:
        self.policy = policy
        self.name = name
        self.stochastic = stochastic
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.action(obs, self.rng if self.stochastic else None)

    def query(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.action(obs)

    def row_key(self) -> Hashable:
        """Victims with equal keys act together in :meth:`act_rows`: one policy, the same noise setting."""
        return (MLPVictim, id(self.policy), self.stochastic)

    @classmethod
    def act_rows(cls, victims: Sequence[MLPVictim], obs: np.ndarray) -> list[np.ndarray]:
        """``[v.act(o) for v, o in zip(victims, obs)]`` with one forward pass, bit for bit (the victims
        share one policy and noise setting: equal :meth:`row_key`)."""
        policy = victims[0].policy
        a = policy.mean_rows(obs)
        if victims[0].stochastic:
            a = a + policy.std * np.stack([v.rng.standard_normal(a.shape[1:]) for v in victims])
        return list(np.clip(a, policy.low, policy.high).astype(np.float32))


def torch_linear_layers(module: Any, dtype: Any = None) -> list[tuple[np.ndarray, np.ndarray, str]] | None:
    """``[(W^T, b, activation)]`` of a torch ``Linear``, or of a ``Sequential`` of ``Linear`` layers each
    followed by ``Tanh``, ``ReLU``, ``Identity`` or nothing (``'identity'``); None when it holds anything else.

    With ``dtype`` the arrays are C-ordered copies of that type; without, views of the float32 parameters.
    """
    import torch

    names = {torch.nn.Tanh: "tanh", torch.nn.ReLU: "relu", torch.nn.Identity: "identity"}
    mods = list(module.children()) if isinstance(module, torch.nn.Sequential) else [module]
    out: list[tuple[np.ndarray, np.ndarray, str]] = []
    for m in mods:
        if isinstance(m, torch.nn.Linear) and m.bias is not None:
            w, b = m.weight.detach().cpu().numpy().T, m.bias.detach().cpu().numpy()
            if dtype is not None:
                w, b = np.array(w, dtype=dtype, order="C"), np.array(b, dtype=dtype)
            out.append((w, b, ""))
        elif type(m) in names and out and not out[-1][2]:
            out[-1] = (out[-1][0], out[-1][1], names[type(m)])
        else:
            return None
    return [(w, b, act or "identity") for w, b, act in out]


def sb3_actor_weights(policy: Any) -> tuple[list[tuple[np.ndarray, np.ndarray]], str]:
    """The (W, b) layers of a stable-baselines3 MLP actor, its action head last, and its activation."""
    hidden, head = torch_linear_layers(policy.mlp_extractor.policy_net), torch_linear_layers(policy.action_net)
    if hidden is None or head is None:
        raise ArcsError("the policy's actor is not Linear layers with Tanh or ReLU activations: it cannot be "
                        "exported as an MLP")
    acts = {act for _, _, act in hidden}
    return [(w, b) for w, b, _ in hidden + head], "relu" if acts == {"relu"} else "tanh"


def export_sb3_policy(model: Any, vecnorm: Any | None, meta: dict[str, Any]) -> MLPPolicy:
    """Turn a stable-baselines3 PPO/A2C MLP actor (and its VecNormalize) into an :class:`MLPPolicy`."""
    policy = model.policy
    weights, activation = sb3_actor_weights(policy)
    d = weights[0][0].shape[0]
    if vecnorm is not None and vecnorm.norm_obs:
        mean, var = vecnorm.obs_rms.mean, vecnorm.obs_rms.var
        clip, eps = vecnorm.clip_obs, vecnorm.epsilon
    else:
        mean, var, clip, eps = np.zeros(d), np.ones(d), np.inf, 0.0
    space = model.action_space
    return MLPPolicy(weights, activation, mean, var, clip, eps, policy.log_std.detach().cpu().numpy(),
                     space.low, space.high, meta)
