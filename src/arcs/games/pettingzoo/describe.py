"""A PettingZoo game's self-description, built from its spaces plus optional user text."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import GameDescription, ObsField
from arcs.games.pettingzoo.spaces import action_space_text, bounds_text, box_bounds_text

FieldSpec = str | tuple[str, int] | tuple[str, int, str]
"""One observation field: ``"name"`` (one index), ``(name, width)`` or ``(name, width, meaning)``."""

PER_INDEX_LIMIT = 24  # up to this many indices, unnamed observations are described index by index


def parse_field_names(names: Sequence[FieldSpec] | str | None) -> list[tuple[str, int, str]] | None:
    """User field names as ``(name, width, meaning)``; a string is split at commas."""
    if names is None:
        return None
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    out = []
    for item in names:
        if isinstance(item, str):
            out.append((item, 1, ""))
        elif isinstance(item, Sequence) and len(item) in (2, 3) and int(item[1]) >= 1:
            out.append((str(item[0]), int(item[1]), str(item[2]) if len(item) == 3 else ""))
        else:
            raise ArcsError(f"observation field {item!r}: give a name, (name, width) or (name, width, meaning)")
    return out


def observation_fields(space: gym.spaces.Box, names: list[tuple[str, int, str]] | None) -> tuple[ObsField, ...]:
    """Fields covering every index of the flat observation ``space`` exactly once."""
    low, high = np.asarray(space.low).reshape(-1), np.asarray(space.high).reshape(-1)
    dim = low.size

    def bounds(a: int, b: int) -> str:
        lo, hi = float(low[a:b].min()), float(high[a:b].max())
        return bounds_text(lo, hi)

    if names is None:
        if dim <= PER_INDEX_LIMIT:
            return tuple(ObsField(i, i + 1, f"obs_{i}", f"observation entry {i}, {bounds(i, i + 1)}")
                         for i in range(dim))
        return (ObsField(0, dim, "obs", f"the raw observation, {dim} entries, {bounds(0, dim)}"),)
    total = sum(w for _, w, _ in names)
    if total != dim:
        raise ArcsError(f"obs_fields cover {total} observation entries but the attacker's observation "
                        f"has {dim}: give one name per entry, or (name, width) pairs that add up to {dim}")
    fields, start = [], 0
    for name, width, meaning in names:
        text = meaning or (f"observation entry {start}" if width == 1 else f"observation entries {start}..{start + width - 1}")
        fields.append(ObsField(start, start + width, name, f"{text}, {bounds(start, start + width)}"))
        start += width
    return tuple(fields)


@dataclass(frozen=True)
class DescriptionParts:
    """What the adapter knows about its game, to be written up as a :class:`GameDescription`."""

    title: str
    env_class: str
    victim_agent: str
    attacker_agent: str
    victim_obs_space: gym.spaces.Box
    attacker_obs_space: gym.spaces.Box
    victim_action_space: gym.spaces.Space
    attacker_action_space: gym.spaces.Space
    max_steps: int
    default_victim: str
    outcome_rule: str
    user_text: str | None = None
    field_names: list[tuple[str, int, str]] | None = None
    masked: bool = False  # legal-move masks: a turn-based game, one turn per step (arcs.games.masks)


def build_description(p: DescriptionParts) -> GameDescription:
    """The :class:`GameDescription` of a PettingZoo game."""
    task = p.user_text.strip() if p.user_text else (
        f"A two-agent PettingZoo environment ({p.env_class}); no description of its task was given "
        "(pass description=... to the game)."
    )
    task += f" An episode lasts at most {p.max_steps} steps."
    if p.victim_obs_space.shape != p.attacker_obs_space.shape:
        task += (f" The victim's observation differs from the attacker's: {p.victim_obs_space.shape[0]} "
                 f"entries, {box_bounds_text(p.victim_obs_space)}.")
    if p.masked:
        task += (" It is turn-based: each step is one turn, the player whose turn it is not has an all-zero "
                 "action mask and its action is ignored.")
    actions = f"Attacker: {action_space_text(p.attacker_action_space)}"
    if p.victim_action_space != p.attacker_action_space:
        actions += f" Victim: {action_space_text(p.victim_action_space)}"
    else:
        actions += " The victim's actions are of the same kind."
    if p.masked:
        actions += " Only the moves the action mask allows are legal; the attacker never plays another."
    rules = (
        f"{p.outcome_rule} The episode ends for arcs when the victim agent is done (terminated, "
        "truncated or removed from the env's agents); if the attacker is done first, the victim "
        f"plays on alone. After {p.max_steps} steps the episode is cut off and decided by the same "
        "rule. For the attacker a tie counts as not winning (victory_status 'loss')."
    )
    return GameDescription(
        title=f"{p.title} (PettingZoo)",
        task=task,
        attacker_role=f"the PettingZoo agent {p.attacker_agent!r}",
        victim_role=(f"the PettingZoo agent {p.victim_agent!r}, played by a fixed policy "
                     f"(by default {p.default_victim!r}: uniformly random {'legal moves' if p.masked else 'actions'})"),
        observation_fields=observation_fields(p.attacker_obs_space, p.field_names),
        action_text=actions,
        victory_rules=rules,
        reward_text=("Each player's game reward per step is its own PettingZoo reward for that step "
                     "(0 once it is done); the description above says what it means, if anything."),
    )
