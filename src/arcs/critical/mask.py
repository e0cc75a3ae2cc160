"""The mask policy pi_M over the victim's observation, its environment and its training.

Convention (the paper's): pi_M(s) = 1 lets the victim act as itself, pi_M(s) = 0
replaces its action by a uniformly random one.  Critical states are those where
pi_M chooses 0.  pi_M is trained with PPO (the attacker's settings) to minimise
the victim's return against a fixed attacker, with the number N of perturbed
steps per episode held in [C2, C1] by the penalties of Theorem 2.

How the penalties enter PPO: N = E[sum_t 1{m_t = 0}] is itself an expected
return, so the exact policy gradient of g1 + g2 is (d(g1+g2)/dN) * grad N.
Each perturbed step therefore carries the reward -d(g1+g2)/dN, evaluated at
the current duals and the last batch's mean N; after every rollout (i.e. before
every mask update) the duals ascend (see :mod:`arcs.critical.lagrangian`, which
also explains why the penalty is taken on the objective's scale).

Budgets, returns and the convergence rule: :class:`arcs.critical.settings.MaskSettings`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv

from arcs.config import PPOConfig
from arcs.critical.lagrangian import DualState
from arcs.critical.settings import MaskSettings
from arcs.games.base import Outcome
from arcs.games.masks import mask_size
from arcs.train.attacker_env import EnvSpec
from arcs.train.ppo import new_model, normalise
from arcs.victims import load_victim
from arcs.victims.base import random_action
from arcs.victims.mlp import sb3_actor_weights

SingleAttacker = Callable[[np.ndarray], np.ndarray]  # one attacker observation -> one action

# The victim's return used by the mask objective: its outcome from its own side.
VICTIM_OUTCOME_VALUE = {Outcome.VICTIM_WIN: 1.0, Outcome.ATTACKER_WIN: -1.0, Outcome.TIE: 0.0}


class MaskEnv(gym.Env):
    """The mask agent's world: it sees the victim's observation and decides 1 (act) or 0 (perturb)."""

    def __init__(self, spec: EnvSpec, attacker: SingleAttacker, include_dense: bool = False,
                 seed: int | None = None, objective: str = "failure") -> None:
        self.game = spec.make_game()
        self.victim = load_victim(spec.victim, self.game, stochastic=spec.victim_stochastic, seed=seed)
        self.attacker = attacker
        self.include_dense = include_dense
        # the mask's reward is the victim's return with this sign: -1 makes it fail (the paper's), +1 win
        self.sign = 1.0 if objective == "rescue" else -1.0
        self.observation_space = self.game.victim_observation_space
        self.action_space = gym.spaces.Discrete(2)
        self.step_cost = 0.0
        self.rng = np.random.default_rng(seed)
        self._vobs: np.ndarray | None = None
        self._aobs: np.ndarray | None = None
        self._n = 0
        self._ret = 0.0

    def set_step_cost(self, cost: float) -> None:
        self.step_cost = float(cost)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed + 17)
        s = int(self.rng.integers(2**31 - 1))
        self._vobs, self._aobs = self.game.reset(seed=s)
        self.victim.reset(seed=s + 1)
        self._n, self._ret = 0, 0.0
        return self._vobs, {}

    def step(self, action):
        perturb = int(action) == 0
        victim_action = self.victim.act(self._vobs)  # always: recurrent victims advance as in play
        if perturb:
            victim_action = random_action(self.game.victim_action_space, self.rng, self._vobs,
                                          mask_size(self.game, "victim"))  # a legal move, with masks
            self._n += 1
        res = self.game.step(victim_action, self.attacker(self._aobs))
        self._vobs, self._aobs = res.victim_obs, res.attacker_obs
        victim_r = res.victim_reward if self.include_dense else 0.0
        if res.done:
            victim_r += VICTIM_OUTCOME_VALUE[res.outcome]
        self._ret += victim_r
        reward = self.sign * victim_r - (self.step_cost if perturb else 0.0)
        info: dict[str, Any] = {}
        if res.done:
            info = {"n_perturbed": self._n, "victim_return": self._ret, "outcome": res.outcome.value,
                    "length": self.game.t if hasattr(self.game, "t") else None}
        return res.victim_obs, reward, res.done, False, info


class MaskPolicy:
    """A trained pi_M: probabilities of perturbing (choosing 0) at victim observations."""

    def __init__(self, model: PPO, obs_rms: Any | None, clip_obs: float = 10.0, epsilon: float = 1e-8) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon

    def _norm(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return obs
        return np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                       -self.clip_obs, self.clip_obs).astype(np.float32)

    def prob_perturb(self, obs: np.ndarray) -> np.ndarray:
        """P(pi_M = 0 | obs) for a batch (or one) of victim observations."""
        x = np.atleast_2d(np.asarray(obs, dtype=np.float32))
        with torch.no_grad():
            t = torch.as_tensor(self._norm(x))
            # pi_M acts in Discrete(2): SB3 annotates .distribution for every kind of distribution
            dist = cast(torch.distributions.Categorical, self.model.policy.get_distribution(t).distribution)
            probs = dist.probs[:, 0]
        return probs.cpu().numpy()

    def fast(self) -> Callable[[np.ndarray], float]:
        """P(pi_M = 0 | one observation) in numpy: the same function, without torch's per-call cost."""
        layers, activation = sb3_actor_weights(self.model.policy)
        *ws, (head_w, head_b) = [(w.astype(np.float64), b.astype(np.float64)) for w, b in layers]
        act = (lambda v: np.maximum(v, 0.0)) if activation == "relu" else np.tanh

        def prob(obs: np.ndarray) -> float:
            x = self._norm(np.asarray(obs, dtype=np.float32)[None]).astype(np.float64)[0]
            for w, b in ws:
                x = act(x @ w + b)
            logits = x @ head_w + head_b
            return float(1.0 / (1.0 + np.exp(logits[1] - logits[0])))

        return prob

    def save(self, stem: str) -> None:
        import pickle

        self.model.save(f"{stem}.zip")
        with open(f"{stem}_obs_rms.pkl", "wb") as f:
            pickle.dump(self.obs_rms, f)

    @classmethod
    def load(cls, stem: str) -> MaskPolicy:
        import pickle

        model = PPO.load(f"{stem}.zip", device="cpu")
        with open(f"{stem}_obs_rms.pkl", "rb") as f:
            obs_rms = pickle.load(f)
        return cls(model, obs_rms)


@dataclass
class MaskTrainResult:
    """A trained mask policy, its duals and one log row per rollout."""

    policy: MaskPolicy
    duals: DualState
    rows: list[dict[str, float]] = field(default_factory=list)

    stopped: str = ""  # why training stopped: "converged", "saturated" or "budget"
    objective: str = "failure"  # what the mask was trained for (MaskSettings.objective)

    def final_mean_n(self, last: int = 3) -> float:
        rows = [r for r in self.rows if r.get("episodes")]
        return float(np.mean([r["mean_n"] for r in rows[-last:]])) if rows else float("nan")

    def final_failure_rate(self, last: int = 10) -> float:
        rows = [r for r in self.rows if r.get("episodes")]
        return float(np.mean([r["victim_failure_rate"] for r in rows[-last:]])) if rows else float("nan")

    @property
    def updates(self) -> int:
        return len(self.rows)

    def summary(self) -> dict[str, Any]:
        """Bounds, duals, budget used and final N / failure rate (for JSON and reports)."""
        d = self.duals
        return {"c1": d.c1, "c2": d.c2, "d1": d.d1, "d2": d.d2, "nu1": d.nu1, "nu2": d.nu2,
                "normalised": d.normalised, "nu_max": d.nu_max, "updates": self.updates, "stopped": self.stopped,
                "objective": self.objective,
                "final_mean_n": self.final_mean_n(), "final_failure_rate": self.final_failure_rate()}


class _DualCallback(BaseCallback):
    """After each rollout: mean N and victim return of finished episodes, dual ascent, new step cost."""

    def __init__(self, duals: DualState, mean_n0: float, log: Callable[[dict], None] | None,
                 stop: _Convergence | None = None) -> None:
        super().__init__()
        self.duals = duals
        self.mean_n = mean_n0
        self.log = log
        self.stop = stop
        self.stopped = "budget"
        self._halt = False
        self.rows: list[dict[str, Any]] = []
        self._ns: list[int] = []
        self._rets: list[float] = []
        self._fails = 0

    def _on_training_start(self) -> None:
        self._set_cost()

    def _set_cost(self) -> None:
        self.cost = self.duals.marginal_cost(self.mean_n)
        self.training_env.env_method("set_step_cost", self.cost)

    def _on_step(self) -> bool:
        if self._halt:
            return False
        for info in self.locals["infos"]:
            if "n_perturbed" in info:
                self._ns.append(info["n_perturbed"])
                self._rets.append(info["victim_return"])
                self._fails += info["outcome"] == Outcome.ATTACKER_WIN.value
        return True

    def _on_rollout_end(self) -> None:
        row: dict[str, Any] = {"timesteps": int(self.num_timesteps), "episodes": len(self._ns),
                               "step_cost": self.cost}
        if self._ns:
            self.mean_n = float(np.mean(self._ns))
            row.update(mean_n=self.mean_n, victim_return=float(np.mean(self._rets)),
                       victim_failure_rate=self._fails / len(self._ns),
                       n_per_episode=[int(n) for n in self._ns])
            self.duals.update(self.mean_n)
        row.update(nu1=self.duals.nu1, nu2=self.duals.nu2)
        for k in ("mean_n", "nu1", "nu2", "victim_return", "victim_failure_rate"):
            if k in row:
                self.logger.record(f"mask/{k}", row[k])
        row["update"] = len(self.rows) + 1
        self.rows.append(row)
        if self.log is not None:
            self.log(row)
        self._ns, self._rets, self._fails = [], [], 0
        self._set_cost()
        if self.stop is not None:
            verdict = self.stop.check(self.rows, self.duals)
            if verdict:
                self.stopped, self._halt = verdict, True


class _Convergence:
    """The stopping rule of :class:`~arcs.critical.settings.MaskSettings` (over all updates so far)."""

    def __init__(self, settings: MaskSettings) -> None:
        self.s = settings
        self.best = -np.inf
        self.best_at = 0

    def check(self, rows: list[dict[str, Any]], duals: DualState) -> str:
        s = self.s
        done = [r for r in rows[-s.window:] if r.get("episodes")]
        if len(rows) < s.window or not done:
            return ""
        rate = float(np.mean([r["victim_failure_rate"] for r in done]))
        if s.objective == "rescue":  # what this mask maximises: the victim not failing
            rate = 1.0 - rate
        n = float(np.mean([r["mean_n"] for r in done]))
        if rate > self.best + s.tolerance:
            self.best, self.best_at = rate, len(rows)
        inside = duals.c2 * 0.9 <= n <= duals.c1 * 1.1
        if not inside:
            return ""
        if rate >= s.saturation and len(rows) >= min(3 * s.window, s.min_updates):
            return "saturated"
        if len(rows) >= s.min_updates and len(rows) - self.best_at >= s.patience:
            return "converged"
        return ""


def train_mask(spec: EnvSpec, attacker: SingleAttacker, duals: DualState, ppo: PPOConfig,
               settings: MaskSettings | None = None, seed: int = 0, previous: MaskTrainResult | None = None,
               log: Callable[[dict], None] | None = None, tensorboard: str | None = None,
               init_perturb_prob: float | None = None, updates: int | None = None) -> MaskTrainResult:
    """Train (or, given ``previous``, re-optimise) pi_M against ``attacker``.

    A new mask trains for at most ``settings.updates`` PPO updates and stops
    when converged; a re-fit runs ``settings.refit_updates`` updates.
    ``updates`` overrides either budget (and then no early stop).  A new mask
    starts by perturbing each step with probability ``init_perturb_prob``
    (default: the middle of [C2, C1] over the game's step limit).
    """
    settings = settings or MaskSettings()
    settings.validate()
    torch.set_num_threads(1)
    game = spec.make_game()
    expected_len = float(game.max_steps)
    mppo = settings.ppo(ppo)
    envs = DummyVecEnv([functools.partial(MaskEnv, spec, attacker, settings.dense_reward, seed=seed * 1000 + i,
                                          objective=settings.objective) for i in range(mppo.n_envs)])
    venv = normalise(envs, mppo)  # the attacker's PPO settings, normalisation included
    if previous is None:
        # stable-baselines3's own rollout loop: the mask's validated results (docs/results.md) were
        # measured with it
        model = new_model(venv, mppo, seed, Path(tensorboard) if tensorboard else None, collector=False)
        # Start near the middle of [C2, C1] perturbations per episode instead of perturbing half the steps.
        p0 = init_perturb_prob if init_perturb_prob is not None else \
            float(np.clip(0.5 * (duals.c1 + duals.c2) / expected_len, 0.005, 0.5))
        with torch.no_grad():
            # action_net is an nn.Linear; torch types Module attributes as Tensor | Module
            cast(torch.nn.Linear, model.policy.action_net).bias.copy_(torch.tensor([np.log(p0), np.log(1 - p0)]))
        mean_n0 = p0 * expected_len
        budget = updates if updates is not None else settings.updates
    else:
        old = previous.policy
        if old.obs_rms is not None:
            venv.obs_rms = old.obs_rms
        model = old.model
        model.set_env(venv)
        # a re-fit logs where its caller says (or not at all), never into the folder the mask was first
        # trained in: that folder's phase is finished, and a copied run folder would write into the original
        model.tensorboard_log = tensorboard
        mean_n0 = previous.final_mean_n(1)
        if not np.isfinite(mean_n0):
            mean_n0 = 0.5 * (duals.c1 + duals.c2)
        budget = updates if updates is not None else settings.refit_updates
    stop = _Convergence(settings) if previous is None and updates is None else None
    cb = _DualCallback(duals, mean_n0, log, stop)
    per_update = mppo.n_steps * mppo.n_envs
    from arcs.train.callbacks import progress_callback

    bar = progress_callback()  # a bar on a terminal only
    model.learn(total_timesteps=budget * per_update, callback=CallbackList([cb, bar]) if bar else cb,
                reset_num_timesteps=previous is None)
    rows = (previous.rows if previous is not None else []) + cb.rows
    return MaskTrainResult(MaskPolicy(model, venv.obs_rms), duals, rows, stopped=cb.stopped,
                           objective=settings.objective)
