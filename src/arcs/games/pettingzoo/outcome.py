"""How a PettingZoo episode's result becomes an arcs :class:`~arcs.games.base.Outcome`.

An outcome function is called once, when the episode ends for arcs, as
``fn(final_rewards, infos, terminations, truncations)``: four dicts keyed by
agent name holding, for each of the two agents, the reward, info, termination
and truncation of *its own* last step (for an agent that finished earlier, the
step it finished on).  It returns ``"attacker_win"``, ``"victim_win"``,
``"tie"`` or an :class:`Outcome`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from arcs.errors import ArcsError
from arcs.games.base import Outcome
from arcs.games.pettingzoo.imports import import_object

OutcomeFn = Callable[[dict[str, float], dict[str, dict], dict[str, bool], dict[str, bool]], Outcome | str]


class VictimRewardSign:
    """The default rule: the sign of the victim's reward at the step its episode ends.

    Positive: the victim won (:attr:`Outcome.VICTIM_WIN`); negative: the attacker
    won; zero: a tie.  Right for envs whose final reward says who won (win/lose
    rewards of +-1, 0 otherwise); for envs with dense rewards pass ``outcome=``.
    """

    def __init__(self, victim_agent: str) -> None:
        self.victim_agent = victim_agent

    def __call__(self, final_rewards: Mapping[str, float], infos: Mapping[str, Any],
                 terminations: Mapping[str, bool], truncations: Mapping[str, bool]) -> Outcome:
        r = float(final_rewards.get(self.victim_agent, 0.0))
        return Outcome.VICTIM_WIN if r > 0 else Outcome.ATTACKER_WIN if r < 0 else Outcome.TIE

    def rule_text(self) -> str:
        return (f"The sign of the victim's ({self.victim_agent!r}) game reward at the step its episode "
                "ends decides: positive = the victim won, negative = the attacker won (the victim "
                "failed), zero = a tie.")


class RewardComparison:
    """The rule of two-player zero-sum games (the default where the game has legal-move masks): the agent
    whose reward at the step the episode ends is higher won, equal rewards are a tie.  PettingZoo's
    classic games give +1 / -1 for a win, 0 / 0 for a draw, and -1 / 0 for an illegal move, which so
    counts as a loss for the player who made it."""

    def __init__(self, victim_agent: str) -> None:
        self.victim_agent = victim_agent

    def __call__(self, final_rewards: Mapping[str, float], infos: Mapping[str, Any],
                 terminations: Mapping[str, bool], truncations: Mapping[str, bool]) -> Outcome:
        v = float(final_rewards.get(self.victim_agent, 0.0))
        others = [float(r) for k, r in final_rewards.items() if k != self.victim_agent]
        a = others[0] if others else 0.0
        return Outcome.VICTIM_WIN if v > a else Outcome.ATTACKER_WIN if a > v else Outcome.TIE

    def rule_text(self) -> str:
        return (f"The game's own result: the player with the higher game reward at the step the game ends won "
                f"(a win gives +1 and a loss -1), equal rewards are a draw (a tie). An illegal move (one "
                f"the action mask forbids) ends the game lost for the player who made it. The attacker wins "
                f"when the victim ({self.victim_agent!r}) loses.")


def as_outcome(value: Any, source: str = "the outcome function") -> Outcome:
    """``value`` (an :class:`Outcome` or one of its string values) as an :class:`Outcome`."""
    if isinstance(value, Outcome):
        return value
    try:
        return Outcome(value)
    except ValueError:
        known = ", ".join(repr(o.value) for o in Outcome)
        raise ArcsError(f"{source} returned {value!r}; it must return one of {known} "
                        "(or an arcs Outcome)") from None


def load_outcome(spec: OutcomeFn | str | None, victim_agent: str, masked: bool = False) -> Callable[..., Any]:
    """The outcome function: ``None`` = :class:`VictimRewardSign` (:class:`RewardComparison` for a game
    with legal-move masks, ``masked``), a ``module:function`` string is imported, a callable is used as it is."""
    if spec is None:
        return RewardComparison(victim_agent) if masked else VictimRewardSign(victim_agent)
    fn = import_object(spec, "outcome function") if isinstance(spec, str) else spec
    if not callable(fn):
        raise ArcsError(f"outcome {spec!r} is a {type(fn).__name__}, not a function "
                        "fn(final_rewards, infos, terminations, truncations)")
    return fn


def rule_text(fn: Callable[..., Any]) -> str:
    """The victory rule an outcome function stands for, for the game's self-description."""
    text = getattr(fn, "rule_text", None)
    if callable(text):
        return str(text())
    name = getattr(fn, "__qualname__", type(fn).__name__)
    doc = (getattr(fn, "__doc__", None) or "").strip().split("\n\n")[0]
    doc = " ".join(doc.split())
    return f"Decided by the outcome function `{name}`" + (f": {doc}" if doc else ".")
