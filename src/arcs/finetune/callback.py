"""Fine-tuning with critical states (Algorithm 1, lines 12-19), as a stable-baselines3 callback.

Each rollout, in order:
1. R_ft is computed for every step with the models as they were before this
   rollout (so the deviations are out of sample), with a^t = pi_A(O_a^t) the
   current attacker's deterministic action (the taken form: the action PPO
   sampled, as P~ is fitted on): the paper's form, or the counterfactual,
   potential or taken option, see :mod:`arcs.finetune.reward`.  dO, dA, dO with a
   neutral attacker action and the action's modelled effect are logged
   (TensorBoard ``finetune/*`` and the phase's ``metrics.jsonl``).
2. R_ft is standardised with a running mean and standard deviation of R_ft
   (all steps seen so far), clipped to [-clip, clip], and rescaled to the
   running standard deviation of the per-step rewards R that PPO sees (already
   normalised by VecNormalize); lambda times that is added to the rollout's
   rewards, and returns and advantages are recomputed, so PPO's update uses
   R_total = R + lambda * R_ft.  Centring matters: dO is typically much larger
   than dA, and an uncentred R_ft is a per-step penalty that would reward ending
   episodes early whatever their outcome (the potential form, a potential
   difference already, is scaled but not centred).  Rescaling to R's own per-step scale
   keeps lambda meaningful as "a fraction of the task reward" for sparse and
   dense rewards alike (a unit-variance R_ft would swamp a sparse outcome reward).
3. P~ and pi~_O are fitted on the rollout (L2 losses).
4. Every K rollouts (attacker updates) the mask pi_M is re-optimised against
   the current attacker.
With ``shape=False`` only step 3 runs: the models learn during pre-training,
and the last ``keep`` transitions are kept for the warm start of P~ and pi~_O
(:meth:`AuxiliaryModels.warm_start`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from arcs.finetune.models import AuxiliaryModels, action_features
from arcs.finetune.reward import CENTRED_FORMS, diagnostics, fine_tune_terms

if TYPE_CHECKING:
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm


class RunningScale:
    """Running mean and standard deviation of a scalar stream (batched parallel updates)."""

    def __init__(self) -> None:
        self.n, self.mean, self.m2 = 0, 0.0, 0.0

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=np.float64).ravel()
        if x.size == 0:
            return
        n, mean = x.size, float(x.mean())
        m2 = float(((x - mean) ** 2).sum())
        total = self.n + n
        delta = mean - self.mean
        self.mean += delta * n / total
        self.m2 += m2 + delta**2 * self.n * n / total
        self.n = total

    @property
    def std(self) -> float:
        return float(np.sqrt(self.m2 / self.n)) if self.n > 1 else 1.0


class CriticalStateCallback(BaseCallback):
    """Adds lambda * R_ft to the attacker's rewards and keeps P~, pi~_O and pi_M up to date."""

    def __init__(self, models: AuxiliaryModels, prob_perturb: Callable[[np.ndarray], np.ndarray] | None,
                 lam: float = 0.3, clip: float = 5.0, refit_every: int = 10,
                 refit_mask: Callable[[Any], Callable[[np.ndarray], np.ndarray]] | None = None,
                 shape: bool = True, log: Callable[[dict], None] | None = None, form: str = "paper",
                 neutral_action: np.ndarray | None = None, keep: int = 0) -> None:
        super().__init__()
        self.models = models
        self.prob_perturb = prob_perturb
        self.lam, self.clip = lam, clip
        self.refit_every = refit_every
        self.refit_mask = refit_mask
        self.shape = shape
        self.log = log
        self.form = form
        self.neutral_action = neutral_action
        self.keep = keep
        self.kept: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []  # for the warm start
        self.scale = RunningScale()
        self.reward_scale = RunningScale()  # per-step rewards R as PPO sees them
        self.effect_obs = RunningScale()  # the taken form's running scales of the action's modelled effects
        self.effect_act = RunningScale()
        self.updates = 0
        self.refits = 0
        self._kept_n = 0
        self.rows: list[dict[str, float]] = []
        self._buf: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def _on_rollout_start(self) -> None:
        self._buf = []

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], self.locals["dones"]
        self._buf.append((np.stack([i["victim_obs"] for i in infos]),
                          np.stack([i["victim_action"] for i in infos]),
                          np.stack([i["victim_next_obs"] for i in infos]),
                          np.asarray(dones, dtype=bool)))
        return True

    def _on_rollout_end(self) -> None:
        buf = cast("OnPolicyAlgorithm", self.model).rollout_buffer  # fine-tuning runs PPO
        steps, n_envs = len(self._buf), buf.n_envs
        vo = np.stack([b[0] for b in self._buf])  # (T, E, d)
        va = np.stack([b[1] for b in self._buf])
        vn = np.stack([b[2] for b in self._buf])
        done = np.stack([b[3] for b in self._buf])  # (T, E)
        taken = buf.actions[:steps].reshape(steps * n_envs, *buf.actions.shape[2:])
        flat = lambda x: x.reshape(steps * n_envs, *x.shape[2:])  # noqa: E731
        row: dict[str, float] = {"timesteps": int(self.num_timesteps)}
        if self.shape and self.models.delta_scale is not None and self.prob_perturb is not None:
            r_ft, parts = self._fine_tune_reward(vo, va, vn, done, buf.observations[:steps],
                                                 buf.actions[:steps])
            self.scale.update(r_ft[parts["paid"]])
            self.reward_scale.update(buf.rewards[:steps])
            centre = self.scale.mean if self.form in CENTRED_FORMS else 0.0
            z = np.clip((r_ft - centre) / (self.scale.std + 1e-8), -self.clip, self.clip)
            shaped = z * parts["paid"] * self.reward_scale.std
            buf.rewards[:steps] += self.lam * shaped.astype(np.float32)
            buf.compute_returns_and_advantage(last_values=self.locals["values"], dones=self.locals["dones"])
            row.update(parts["diagnostics"])
            row.update(r_ft_added_std=float(self.lam * shaped.std()), reward_std=self.reward_scale.std,
                       mask_perturb_prob=parts["mask_prob"])
        stats = self.models.fit(flat(vo), flat(va), taken, flat(vn))
        row.update(transition_loss=stats.transition_loss, transition_baseline=stats.transition_baseline,
                   policy_loss=stats.policy_loss, policy_baseline=stats.policy_baseline)
        if self.keep:
            self.kept.append((flat(vo), flat(va), taken.copy(), flat(vn)))
            self._kept_n += len(self.kept[-1][0])
            while self._kept_n - len(self.kept[0][0]) >= self.keep:
                self._kept_n -= len(self.kept.pop(0)[0])
        self.updates += 1
        if self.shape and self.refit_mask is not None and self.updates % self.refit_every == 0:
            self.refit()
            row["mask_refit"] = float(self.refits)
        for k, v in row.items():
            if k != "timesteps":
                self.logger.record(f"finetune/{k}", v)
        self.rows.append(row)
        if self.log is not None:
            self.log(row)

    def refit(self) -> None:
        """Re-optimise pi_M against the current attacker now."""
        assert self.refit_mask is not None
        self.prob_perturb = self.refit_mask(self.model)
        self.refits += 1

    def _fine_tune_reward(self, vo: np.ndarray, va: np.ndarray, vn: np.ndarray, done: np.ndarray,
                          attacker_obs: np.ndarray, taken: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        steps, n_envs = done.shape
        flat = lambda x: x.reshape(steps * n_envs, *x.shape[2:])  # noqa: E731
        if self.form == "taken":  # the actions PPO sampled, as P~ is fitted on them
            action = flat(taken)
        else:  # the policy's mean action
            with torch.no_grad():
                obs_t = torch.as_tensor(attacker_obs.reshape(steps * n_envs, -1), dtype=torch.float32)
                action = self.model.policy._predict(obs_t, deterministic=True).cpu().numpy()
        neutral = np.broadcast_to(self._neutral(action), action.shape)
        pred_next = self.models.predict_next_obs(flat(vo), flat(va), action)
        pred_next0 = self.models.predict_next_obs(flat(vo), flat(va), neutral)
        pred_act = self.models.predict_victim_action(pred_next)
        pred_act0 = self.models.predict_victim_action(pred_next0)
        # A_o^{t+1}: the victim's action one step later in the same episode.
        next_act = np.zeros_like(va)
        next_act[:-1] = va[1:]
        valid = np.zeros((steps, n_envs), dtype=bool)
        valid[:-1] = ~done[:-1]
        target = action_features(self.models.victim_space, flat(next_act))
        assert self.prob_perturb is not None  # the caller checks it
        mask_prob = np.asarray(self.prob_perturb(flat(vn))).reshape(steps, n_envs)
        mask_prob_now = np.asarray(self.prob_perturb(flat(vo))).reshape(steps, n_envs) \
            if self.form == "potential" else None
        shape = (steps, n_envs, -1)
        if self.form == "taken":  # the running means include this rollout's own effects
            self.effect_obs.update(np.linalg.norm(pred_next - pred_next0, axis=-1).reshape(steps, n_envs)[valid])
            self.effect_act.update(np.linalg.norm(pred_act - pred_act0, axis=-1).reshape(steps, n_envs)[valid])
        terms = fine_tune_terms(pred_next.reshape(shape), pred_next0.reshape(shape), vn, pred_act.reshape(shape),
                                pred_act0.reshape(shape), target.reshape(shape), mask_prob, valid, self.form,
                                mask_prob_now=mask_prob_now, done=done, gamma=float(cast("OnPolicyAlgorithm", self.model).gamma),
                                scale_obs=self.effect_obs.mean, scale_act=self.effect_act.mean)
        return terms.r_ft, {"paid": terms.paid, "diagnostics": diagnostics(terms),
                            "mask_prob": float(mask_prob.mean())}

    def _neutral(self, mean_action: np.ndarray) -> np.ndarray:
        if self.neutral_action is not None:
            return np.asarray(self.neutral_action, dtype=mean_action.dtype)
        return np.zeros(mean_action.shape[1:], dtype=mean_action.dtype)
