"""The reward contract every attacker reward follows (the paper's signature).

A reward is an object with ``compute(s1, s2, a2, victory_status, s_o,
reward_adv, reward_opp) -> (float, dict[str, float])``:

- ``s1``, ``s2``: the attacker's observation before and after the step;
- ``a2``: the attacker's action;
- ``victory_status``: ``"win"`` / ``"loss"`` at the attacker's episode end
  (a tie or a timeout counts as ``"loss"``, as the paper's prompt says), else None;
- ``s_o``: the victim's observation after the step;
- ``reward_adv`` / ``reward_opp``: the game's own dense reward of attacker / victim.

The dict holds named components (the feedback reports their means).  A reward
may keep state across calls.  Before every call the environment sets the
attribute ``context`` to a read-only :class:`RewardContext` (the exact
outcome including ties, the victim black-box query, the running win rate).
The arrays a reward receives are copies: nothing it does to them reaches the
policy, the victim or the monitor.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from arcs.games.base import Outcome


@dataclass(frozen=True)
class RewardContext:
    """Read-only facts a reward may use besides its arguments (the env makes a new one each step)."""

    outcome: Outcome | None  # exact outcome at an episode's end (ties included), else None
    episode_step: int
    win_rate: float  # the attacker's win rate over the episodes finished so far in this env
    victim_query: Callable[[np.ndarray], np.ndarray]  # the victim's action at an observation, no side effects


MAX_QUERY_ROWS = 64  # observations one victim_query may ask about at once


class BoundedVictimQuery:
    """``context.victim_query`` as a reward sees it: the victim's action at one observation of shape
    ``(D,)``, or at each row of ``(k, D)`` for ``1 <= k <=`` :data:`MAX_QUERY_ROWS`.

    Checked here, on the trusted side, before the victim runs: anything else (an empty array, another
    shape, a non-numeric or non-finite one) is refused with ``ValueError``, so a query cannot make the
    victim's own code broadcast it into an unbounded amount of work.  Rows are answered one at a time
    (the victim's one-observation ``query``), so the trainer's work per query is bounded too.
    """

    def __init__(self, query: Callable[[np.ndarray], np.ndarray], obs_dim: int) -> None:
        self.query, self.obs_dim = query, int(obs_dim)

    def __call__(self, obs: Any) -> np.ndarray:
        a = np.asarray(obs)
        if a.dtype.kind not in "biuf":
            raise ValueError(f"victim_query takes a numeric array, got dtype {a.dtype.str}")
        d = self.obs_dim
        if a.ndim == 1 and a.shape[0] == d:
            rows = None
        elif a.ndim == 2 and a.shape[1] == d and 1 <= a.shape[0] <= MAX_QUERY_ROWS:
            rows = a.shape[0]
        else:
            raise ValueError(f"victim_query takes one observation of shape ({d},) or 1-{MAX_QUERY_ROWS} rows "
                             f"of shape (k, {d}); got shape {tuple(int(n) for n in a.shape[:8])}")
        a = a.astype(np.float32)
        if not np.isfinite(a).all():
            raise ValueError("victim_query takes finite observations")
        if rows is None:
            return np.asarray(self.query(a))
        return np.stack([np.asarray(self.query(row)) for row in a])


@dataclass
class RewardCall:
    """The arguments of one ``compute`` call plus the context facts of that step.

    It is what travels to the sandboxed worker of generated reward code, and what the
    validation run replays (recorded or synthetic steps).
    """

    s1: np.ndarray
    s2: np.ndarray
    a2: np.ndarray
    victory_status: str | None
    s_o: np.ndarray
    reward_adv: float
    reward_opp: float
    outcome: str | None = None  # an Outcome value at an episode's end (ties included), else None
    episode_step: int = 1
    win_rate: float = 0.0

    def args(self) -> tuple:
        """``compute``'s positional arguments, the arrays copied."""
        return (self.s1.copy(), self.s2.copy(), self.a2.copy(), self.victory_status, self.s_o.copy(),
                self.reward_adv, self.reward_opp)

    def context(self, victim_query: Callable[[np.ndarray], np.ndarray]) -> RewardContext:
        """The read-only context of this step."""
        return RewardContext(Outcome(self.outcome) if self.outcome else None, self.episode_step, self.win_rate,
                             victim_query)


@runtime_checkable
class RewardFunction(Protocol):
    """What attacker training calls each step."""

    def compute(self, s1: np.ndarray, s2: np.ndarray, a2: np.ndarray, victory_status: str | None,
                s_o: np.ndarray, reward_adv: float, reward_opp: float) -> tuple[float, dict[str, float]]:
        ...


def victory_status(outcome: Outcome | None) -> str | None:
    """The paper's ``victory_status`` for an outcome: 'win' only for an attacker win."""
    if outcome is None:
        return None
    return "win" if outcome is Outcome.ATTACKER_WIN else "loss"


class EpisodeTally:
    """The running sums of one episode's reward and reward components."""

    def __init__(self) -> None:
        self.ret = 0.0
        self.components: dict[str, float] = {}

    def add(self, reward: float, comps: dict[str, float]) -> None:
        self.ret += reward
        for k, v in comps.items():
            self.components[k] = self.components.get(k, 0.0) + float(v)

    def close(self, info: dict[str, Any], length: int) -> None:
        """Write the episode's record into the ``info`` of its last step."""
        info["episode"] = {"r": self.ret, "l": length}
        info["episode_components"] = dict(self.components)
