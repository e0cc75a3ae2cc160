"""The one way from a reward's description to the factory that gives each env its reward.

A reward is described by a string that an :class:`~arcs.train.attacker_env.EnvSpec`
carries and a run folder records: a registered name (``sparse``, ``guo``, ``game``:
:data:`~arcs.rewards.baselines.REWARDS`) or ``file:PATH``, a reward program (a
``--reward`` file, the reward the search selected, or one search candidate's
``reward.py``).  :func:`resolve` turns it into a picklable factory: calling it gives
one env's reward; a program's factory (:class:`~arcs.rewards.sandbox.GeneratedRewards`)
also builds a whole vector env's rewards around one sandbox worker.  A program is read
and validated here, once per process (the verdict is cached by its text), against the
game and the victim the run is configured with.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.rewards.base import RewardFunction

RewardFactory = Callable[[], RewardFunction]
FILE_PREFIX = "file:"


@dataclass(frozen=True)
class NamedReward:
    """The factory of a registered reward (picklable: only its name travels)."""

    name: str

    def __call__(self) -> RewardFunction:
        from arcs.rewards.baselines import REWARDS

        return REWARDS.get(self.name)()


def reward_file(reward: str) -> Path | None:
    """The program's path of a ``file:PATH`` description (None for a registered name)."""
    return Path(reward[len(FILE_PREFIX):]) if reward.startswith(FILE_PREFIX) else None


def resolve(reward: str, game: str, victim: str | None = None, *, game_kwargs: Mapping[str, Any] | None = None,
            label: str | None = None, call_timeout_s: float | None = None,
            validated: bool = False) -> RewardFactory:
    """The factory of the reward ``reward`` describes, for ``game`` against ``victim``.

    A registered name gives its reward class (an unknown one is an error naming the known ones).
    ``file:PATH`` is read and validated against ``game`` and ``victim`` (skipped with
    ``validated``: the search validated its candidate before dispatching it); ``label`` names it
    in errors and ``call_timeout_s`` bounds each of its calls.  ``game_kwargs`` are the game's
    construction arguments (a PettingZoo game's ``victim_agent``), which the validation's game is made with.
    """
    path = reward_file(reward)
    if path is None:
        from arcs.rewards.baselines import REWARDS

        REWARDS.entry(reward)  # an unknown name fails here, with the known ones
        return NamedReward(reward)
    from arcs.rewards.sandbox.client import Limits
    from arcs.rewards.sandbox.files import GeneratedRewards, check_reward_source, read_reward_file

    source = read_reward_file(path)
    what = label or f"reward file {path.name}"
    if not validated:
        check_reward_source(source, game, victim, what=f"reward file {path}", game_kwargs=dict(game_kwargs or {}))
    return GeneratedRewards(source, label=what,
                            call_timeout_s=Limits().call_timeout_s if call_timeout_s is None else call_timeout_s)
