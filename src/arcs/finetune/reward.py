"""R_ft, the fine-tuning reward of Algorithm 1 (line 16), as pure functions of model outputs.

Paper (the default, ``rft="paper"``)::

    dO   = || P~(O_o^t, A_o^t, pi_A(O_a^t)) - O_o^{t+1} ||_2
    dA   = || pi~_O(P~(O_o^t, A_o^t, pi_A(O_a^t))) - A_o^{t+1} ||_2
    R_ft = (-dO + dA) * (1 - pi_M(O_o^{t+1}))

``rft="counterfactual"`` (an option): measured in the first grids, dO is
almost all model error (about ten times dA, nearly the same with the taken
action as with a neutral one), so the paper's R_ft mostly pays the attacker
for visiting states where P~ predicts well.  The counterfactual form compares
the models' predictions with the policy's action against a neutral attacker
action, so model error common to both cancels and what is left is the
*effect* of the attacker's action:

    dO_cf = || P~(., ., pi_A) - P~(., ., a_0) ||_2
    dA_cf = || pi~_O(P~(., ., pi_A)) - pi~_O(P~(., ., a_0)) ||_2
    R_ft  = (-dO_cf + dA_cf) * (1 - pi_M(O_o^{t+1}))

i.e. the paper's intent (a small change to what the victim sees that moves
its action a lot, at critical states) without the model-error term.
``rft="potential"`` (an option, ours rather than the paper's): both forms above
pay for a small effect on what the victim sees, but in a contact game such as
sumo the attacker wins *by* moving the victim, so they pull it away from what
wins.  This form uses the mask as a map of where the victim is fragile
instead: with Phi(O_o) = P(pi_M = 0 | O_o), the mask's probability that a
random victim action here would hurt the victim,

    R_ft = gamma * Phi(O_o^{t+1}) * (1 - done^t) - Phi(O_o^t)

a potential-based shaping term (Ng et al. 1999): it pays the attacker for
bringing the victim into its critical states, and because it telescopes along
an episode it cannot change which attacker policy is optimal on R, only how
fast PPO finds it.  It is not centred (a per-step constant would change the
incentive to end episodes), only scaled.

``rft="taken"`` (an option, ours): the counterfactual form at the action the
attacker actually took, a^t sampled by PPO, rather than the policy's mean.  Paid
at the mean action, R_ft depends on the state alone, and PPO's gradient cannot
tell which of its actions earned it; paid at the taken action, it rewards the
actions that move the victim's predicted action most for the least change to
what it sees.  Each term is divided by its own running mean over the run's steps
so far (``scale_obs``, ``scale_act``), so that P~'s larger observation
deviations do not swamp the action term, and the sum is not centred: the two
unit-mean terms nearly cancel on average, and the mask's factor, the critical
weight, is what is left to pay:

    R_ft = (dA_cf(a^t) / mean dA_cf - dO_cf(a^t) / mean dO_cf) * (1 - pi_M(O_o^{t+1}))

``(1 - pi_M)`` is taken as its expectation under the stochastic mask,
P(pi_M = 0 | O_o^{t+1}).  In the paper's and the counterfactual forms steps
without a next victim action get 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RFT_FORMS = ("paper", "counterfactual", "potential", "taken")
CENTRED_FORMS = ("paper", "counterfactual")  # R_ft is standardised around its running mean


@dataclass
class FineTuneTerms:
    """Per-step R_ft and the diagnostics logged beside it (all shaped (T, E))."""

    r_ft: np.ndarray
    delta_obs: np.ndarray  # dO with the policy's action
    delta_act: np.ndarray  # dA with the policy's action
    delta_obs_neutral: np.ndarray  # dO with the neutral action
    action_effect_obs: np.ndarray  # || P~(pi_A) - P~(a_0) ||
    action_effect_act: np.ndarray  # || pi~_O(P~(pi_A)) - pi~_O(P~(a_0)) ||
    valid: np.ndarray  # steps with an A_o^{t+1} (the diagnostics' steps)
    paid: np.ndarray  # steps that get R_ft (valid, or every step for the potential form)


def _norm(x: np.ndarray) -> np.ndarray:
    return np.linalg.norm(x, axis=-1)


def fine_tune_terms(pred_next: np.ndarray, pred_next_neutral: np.ndarray, next_obs: np.ndarray,
                    pred_act: np.ndarray, pred_act_neutral: np.ndarray, next_act: np.ndarray,
                    mask_prob: np.ndarray, valid: np.ndarray, form: str = "paper",
                    mask_prob_now: np.ndarray | None = None, done: np.ndarray | None = None,
                    gamma: float = 0.99, scale_obs: float = 1.0, scale_act: float = 1.0) -> FineTuneTerms:
    """R_ft for every step from the models' predictions (trailing axis: features).

    ``pred_next`` / ``pred_act``: P~ and pi~_O(P~) with the policy's action;
    ``*_neutral``: the same with the neutral action; ``next_obs`` / ``next_act``:
    the real O_o^{t+1} and A_o^{t+1} (as features); ``mask_prob``:
    P(pi_M = 0 | O_o^{t+1}); ``valid``: steps that have an A_o^{t+1}.  The
    potential form also needs ``mask_prob_now`` (P(pi_M = 0 | O_o^t)), ``done``
    (episode ends at step t) and the attacker's ``gamma``; every step is valid for it.
    The taken form divides the action's effect on P~ and on pi~_O by ``scale_obs``
    and ``scale_act`` (the caller's running means of those effects).
    """
    if form not in RFT_FORMS:
        raise ValueError(f"unknown R_ft form {form!r}; forms: {', '.join(RFT_FORMS)}")
    d_obs, d_act = _norm(pred_next - next_obs), _norm(pred_act - next_act)
    d_obs0 = _norm(pred_next_neutral - next_obs)
    eff_obs, eff_act = _norm(pred_next - pred_next_neutral), _norm(pred_act - pred_act_neutral)
    if form == "potential":
        if mask_prob_now is None or done is None:
            raise ValueError("the potential form needs mask_prob_now and done")
        r = gamma * mask_prob * ~done.astype(bool) - mask_prob_now
        return FineTuneTerms(r, d_obs, d_act, d_obs0, eff_obs, eff_act, valid.astype(bool),
                             np.ones(r.shape, dtype=bool))
    if form == "paper":
        r = (-d_obs + d_act) * mask_prob
    elif form == "taken":
        r = (-eff_obs / max(scale_obs, 1e-12) + eff_act / max(scale_act, 1e-12)) * mask_prob
    else:
        r = (-eff_obs + eff_act) * mask_prob
    return FineTuneTerms(r * valid, d_obs, d_act, d_obs0, eff_obs, eff_act, valid.astype(bool), valid.astype(bool))


def diagnostics(t: FineTuneTerms) -> dict[str, float]:
    """Means over valid steps: dO, dA, dO with a neutral action, how much of dO the action explains."""
    v = t.valid
    if not v.any():
        return {}
    d_obs, d_obs0 = float(t.delta_obs[v].mean()), float(t.delta_obs_neutral[v].mean())
    return {"delta_obs": d_obs, "delta_act": float(t.delta_act[v].mean()), "delta_obs_neutral": d_obs0,
            # > 0: the policy's action brings P~'s prediction closer to what happened than a neutral action
            "delta_obs_explained": (d_obs0 - d_obs) / d_obs0 if d_obs0 > 0 else 0.0,
            "action_effect_obs": float(t.action_effect_obs[v].mean()),
            "action_effect_act": float(t.action_effect_act[v].mean()),
            "frac_delta_act_above_delta_obs": float((t.delta_act[v] > t.delta_obs[v]).mean()),
            "r_ft_mean": float(t.r_ft[t.paid].mean())}
