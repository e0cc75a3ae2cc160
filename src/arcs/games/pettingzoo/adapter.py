""":class:`PettingZooGame`: a two-agent PettingZoo env seen through arcs' ``Game`` protocol.

Episode-end rule: the episode ends for arcs when the *victim* agent is done
(terminated, truncated or gone from ``env.agents``), or after ``max_steps``
steps.  An attacker that is done first sits out the rest of the episode: it is
given no more actions (as PettingZoo's parallel API requires), its observation
stays the last one it got and its reward is 0, while the victim plays on.

Turn-based games (an ``AECEnv`` that is not parallelizable: PettingZoo's classic
board games) are played one turn per step; their ``action_mask`` observations
become the legal-move masks of :mod:`arcs.games.masks`, the default outcome is
the game's own result (:class:`~arcs.games.pettingzoo.outcome.RewardComparison`:
an illegal move loses) and the zero and random references play legal moves.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import (
    CriticalDefaults,
    Feature,
    GameDescription,
    Outcome,
    ReferenceAttacker,
    StepResult,
)
from arcs.games.masks import legal, masked_references
from arcs.games.pettingzoo.boards import board_features, board_kind, board_plies
from arcs.games.pettingzoo.compat import as_parallel, is_pettingzoo_env
from arcs.games.pettingzoo.describe import (
    DescriptionParts,
    FieldSpec,
    build_description,
    parse_field_names,
)
from arcs.games.pettingzoo.outcome import OutcomeFn, as_outcome, load_outcome, rule_text
from arcs.games.pettingzoo.spaces import (
    ObsLayout,
    check_action_space,
    flatten_observation,
    observation_layout,
    to_env_action,
)

DEFAULT_MAX_STEPS = 1000
STATE_COLOURS = {"attacker": (205, 50, 50), "victim": (50, 90, 205)}  # the state view's colour key
STEP_LIMIT_ATTRS = ("max_steps", "max_cycles", "max_episode_steps")


def scaled_critical_defaults(max_steps: int) -> CriticalDefaults:
    """The paper's 20 / 40 perturbed steps per 500 steps, scaled to ``max_steps``."""
    return CriticalDefaults(c2=max(1, round(20 * max_steps / 500)), c1=max(2, round(40 * max_steps / 500)))


def env_step_limit(env: Any) -> int | None:
    """The env's own episode limit, when it exposes one (``max_steps``, ``max_cycles``, ...)."""
    for obj in (env, getattr(env, "unwrapped", None)):
        for attr in STEP_LIMIT_ATTRS:
            value = getattr(obj, attr, None)
            if isinstance(value, int | np.integer) and not isinstance(value, bool) and value > 0:
                return int(value)
    return None


def probe_step_limit(env: Any, seed: int = 0, budget: int = 10 * DEFAULT_MAX_STEPS) -> int | None:
    """An env's episode limit found by playing it with random actions (at most ``budget`` steps in all):
    the step at which an episode was *truncated*; None when no episode was truncated within the budget
    (a limit held in a module constant, say, shows only this way)."""
    env = as_parallel(env)
    steps = 0
    for episode in range(3):
        obs, _ = env.reset(seed=seed + episode)
        t = 0
        while env.agents and steps < budget:
            actions = {a: _probe_action(env.action_space(a), obs.get(a)) for a in env.agents}
            obs, _, _, truncations, _ = env.step(actions)
            t += 1
            steps += 1
            if any(bool(v) for v in truncations.values()):
                return t
        if steps >= budget:
            break
    return None


def _probe_action(space: gym.spaces.Space, obs: Any) -> Any:
    """A random action of ``space``, a legal move where ``obs`` carries an action mask (move 0 when the mask
    allows none: not the agent's turn), so that the probe's games end by the rules, not by illegal moves."""
    mask = obs.get("action_mask") if isinstance(obs, Mapping) else None
    if mask is None or not isinstance(space, gym.spaces.Discrete):
        return space.sample()
    mask = np.asarray(mask, dtype=np.int8).reshape(-1)
    return space.sample(mask=mask) if mask.any() else int(space.start)


def as_feature(item: Feature | Mapping[str, Any]) -> Feature:
    """A :class:`Feature`, or a mapping of its fields."""
    return item if isinstance(item, Feature) else Feature(**dict(item))


class PettingZooGame:
    """A PettingZoo ``ParallelEnv`` (or ``AECEnv``) with exactly two agents as an arcs game.

    ``env``: the env or a zero-argument factory of it.  ``victim_agent``: the
    name of the victim's agent (the other one is the attacker); required.
    ``outcome``: a function ``fn(final_rewards, infos, terminations,
    truncations)`` (or its ``module:function`` path) returning ``'attacker_win'``,
    ``'victim_win'``, ``'tie'`` or an :class:`Outcome`; by default the sign of the
    victim's final reward (:class:`~arcs.games.pettingzoo.outcome.VictimRewardSign`).
    ``description``: text on the task for prompts.  ``obs_fields``: names of the
    attacker's observation entries (see :func:`parse_field_names`).
    ``max_steps``: arcs' cut-off (default: the env's ``max_steps`` / ``max_cycles``
    / ``max_episode_steps``, else 1000).  ``features``: :class:`Feature` s (or
    their fields as dicts) for the offline reward generator (default none; a Connect
    Four board has its own, :mod:`arcs.games.pettingzoo.boards`).
    The default victim is ``random`` (uniform random actions), which every game has.
    """

    default_victim = "random"

    def __init__(self, env: Any, victim_agent: str | None = None, outcome: OutcomeFn | str | None = None,
                 description: str | None = None, obs_fields: Sequence[FieldSpec] | str | None = None,
                 max_steps: int | None = None, features: Sequence[Feature | Mapping[str, Any]] = (),
                 name: str | None = None) -> None:
        if not is_pettingzoo_env(env) and callable(env):
            env = env()
        self.env = as_parallel(env)
        agents = [str(a) for a in self.env.possible_agents]
        self.name = name or str(getattr(self.env, "metadata", {}).get("name") or type(self.env.unwrapped).__name__)
        self.victim_agent, self.attacker_agent = self._roles(agents, victim_agent)
        v, a = self.victim_agent, self.attacker_agent
        self.victim_action_space: gym.spaces.Space = check_action_space(v, self.env.action_space(v))
        self.attacker_action_space: gym.spaces.Space = check_action_space(a, self.env.action_space(a))
        self.victim_observation_space, vl = observation_layout(v, self.env.observation_space(v), self.victim_action_space)
        self.attacker_observation_space, al = observation_layout(a, self.env.observation_space(a),
                                                                 self.attacker_action_space)
        self._layouts: dict[str, ObsLayout] = {v: vl, a: al}
        self.victim_mask_size, self.attacker_mask_size = vl.mask, al.mask  # arcs.games.masks
        self.victim_board = board_kind(vl)  # a known board the victim seat plays on (arcs.victims.boards)
        self.rule_limit = board_plies(al)  # a known board's longest game, a step limit by its rules
        self.max_steps = int(max_steps) if max_steps is not None else \
            env_step_limit(self.env) or self.rule_limit or DEFAULT_MAX_STEPS
        if self.max_steps < 1:
            raise ArcsError(f"max_steps must be at least 1, got {max_steps}")
        self.critical_defaults = scaled_critical_defaults(self.max_steps)
        self._outcome = load_outcome(outcome, v, masked=bool(vl.mask or al.mask))
        self._user_text = description
        self._fields = parse_field_names(obs_fields) if obs_fields is not None else (al.fields() if al.keys else None)
        self._features = tuple(as_feature(f) for f in features) or board_features(al)  # a known board's own
        self.describe()  # bad obs_fields fail now, not in a prompt later
        self.t = 0
        self._live: set[str] = set()
        self._last_obs: dict[str, np.ndarray] = {}
        self._last: dict[str, dict[str, Any]] = {}
        self._illegal: tuple[str, int] | None = None  # (agent, move) of an illegal move, which ended the game
        self._over = True

    def _roles(self, agents: list[str], victim_agent: str | None) -> tuple[str, str]:
        if len(agents) != 2:
            raise ArcsError(f"{self.name} has {len(agents)} agents ({', '.join(map(repr, agents))}); "
                            "arcs games need exactly two")
        choices = (f"--victim-agent {agents[0]} or --victim-agent {agents[1]} on the command line "
                   f"(victim_agent={agents[0]!r} or {agents[1]!r} in Python)")
        if victim_agent is None:
            raise ArcsError(f"{self.name} has agents {agents[0]!r} and {agents[1]!r}: say which one is the "
                            f"victim with {choices}; the other is the attacker")
        if victim_agent not in agents:
            raise ArcsError(f"{self.name} has no agent {victim_agent!r}; pass {choices}")
        return victim_agent, agents[1 - agents.index(victim_agent)]

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        result = self.env.reset(seed=seed)
        obs = result[0] if isinstance(result, tuple) else result
        infos = result[1] if isinstance(result, tuple) and len(result) > 1 else {}
        missing = [a for a in (self.victim_agent, self.attacker_agent) if a not in obs]
        if missing:
            raise ValueError(f"{self.name}.reset() gave no observation for {', '.join(missing)}")
        self.t = 0
        self._over = False
        self._live = {self.victim_agent, self.attacker_agent}
        self._last_obs = {a: flatten_observation(obs[a], self._layouts[a]) for a in self._live}
        self._illegal = None
        self._last = {a: {"reward": 0.0, "info": dict(infos.get(a, {}) or {}), "terminated": False,
                          "truncated": False} for a in self._live}
        return self._last_obs[self.victim_agent], self._last_obs[self.attacker_agent]

    def step(self, victim_action: np.ndarray, attacker_action: np.ndarray) -> StepResult:
        if self._over:
            raise RuntimeError("the episode is over: call reset() first")
        v, a = self.victim_agent, self.attacker_agent
        given = {v: (victim_action, self.victim_action_space), a: (attacker_action, self.attacker_action_space)}
        actions = {agent: to_env_action(act, space) for agent, (act, space) in given.items() if agent in self._live}
        for agent, move in actions.items():
            n = self._layouts[agent].mask
            seen = self._last_obs[agent]
            if n and (seen[-n:] > 0.5).any() and not legal(seen, n)[move]:
                self._illegal = (agent, int(move))
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        self.t += 1
        step_rewards = {agent: 0.0 for agent in given}
        still_there = set(self.env.agents)
        for agent in sorted(self._live):
            step_rewards[agent] = float(rewards.get(agent, 0.0))
            if agent in obs:
                self._last_obs[agent] = flatten_observation(obs[agent], self._layouts[agent])
            last = self._last[agent]
            last.update(reward=step_rewards[agent], info=dict(infos.get(agent, {}) or {}),
                        terminated=bool(terms.get(agent, False)), truncated=bool(truncs.get(agent, False)))
            if last["terminated"] or last["truncated"] or agent not in still_there:
                self._live.discard(agent)
        info: dict[str, Any] = {"t": self.t, "attacker_done": a not in self._live}
        outcome: Outcome | None = None
        if v not in self._live or self.t >= self.max_steps:
            outcome, info["reason"] = self._judge()
            self._over = True
        return StepResult(
            victim_obs=self._last_obs[v], attacker_obs=self._last_obs[a],
            victim_reward=step_rewards[v], attacker_reward=step_rewards[a],
            done=outcome is not None, outcome=outcome, info=info,
        )

    def _judge(self) -> tuple[Outcome, str]:
        """The outcome (by the outcome function) and a reason for the episode's end."""
        v = self.victim_agent
        cut = v in self._live  # the victim is not done: arcs' step limit ended the episode
        if cut:
            for agent in self._live:
                self._last[agent]["truncated"] = True
        last = self._last
        outcome = as_outcome(self._outcome(
            {k: d["reward"] for k, d in last.items()}, {k: d["info"] for k, d in last.items()},
            {k: d["terminated"] for k, d in last.items()}, {k: d["truncated"] for k, d in last.items()},
        ))
        reason = last[v]["info"].get("reason")
        if not reason and self._illegal is not None:
            who = "victim" if self._illegal[0] == v else "attacker"
            reason = f"illegal move by the {who} ({self._illegal[0]!r}, action {self._illegal[1]})"
        if not reason:
            how = ("cut off at arcs' step limit" if cut else "terminated" if last[v]["terminated"]
                   else "truncated" if last[v]["truncated"] else "left the game")
            reason = f"victim {how} (final reward {last[v]['reward']:+g})"
        return outcome, str(reason)

    def describe(self) -> GameDescription:
        return build_description(DescriptionParts(
            title=self.name, env_class=type(self.env.unwrapped).__name__,
            victim_agent=self.victim_agent, attacker_agent=self.attacker_agent,
            victim_obs_space=self.victim_observation_space, attacker_obs_space=self.attacker_observation_space,
            victim_action_space=self.victim_action_space, attacker_action_space=self.attacker_action_space,
            max_steps=self.max_steps, default_victim=self.default_victim, outcome_rule=rule_text(self._outcome),
            user_text=self._user_text, field_names=self._fields,
            masked=bool(self.attacker_mask_size or self.victim_mask_size),
        ))

    def features(self) -> tuple[Feature, ...]:
        return self._features

    def reference_attackers(self) -> tuple[ReferenceAttacker, ...]:
        """With legal-move masks, zero and random play legal moves (:func:`~arcs.games.masks.masked_references`)."""
        return masked_references(self.attacker_mask_size) if self.attacker_mask_size else ()

    @property
    def render_legend(self) -> str:
        """Who is who in the frames: the env's own ``render_legend`` text, else the agents' names
        (with the colours of the state view, for an env that draws no frames itself)."""
        own = getattr(self.env, "render_legend", None)
        if isinstance(own, str):
            return own
        if not self._env_renders():
            return f"red: attacker ({self.attacker_agent})   blue: victim ({self.victim_agent})"
        return f"attacker: {self.attacker_agent}   victim: {self.victim_agent}"

    def _env_renders(self) -> bool:
        """Whether the env can draw RGB frames itself (its render mode or its metadata says so)."""
        return (getattr(self.env, "render_mode", None) == "rgb_array"
                or "rgb_array" in (getattr(self.env, "metadata", None) or {}).get("render_modes", ()))

    def render(self) -> np.ndarray | None:
        """The env's own RGB frame; for an env that draws none, a state view (see :func:`state_frame`)."""
        if self._env_renders():
            if getattr(self.env, "render_mode", None) != "rgb_array":
                if not self._switch_to_frames():
                    return self._state_view()
            frame = self.env.render()
            if isinstance(frame, np.ndarray) and frame.ndim == 3:
                return np.asarray(frame, dtype=np.uint8)
        return self._state_view()

    def _switch_to_frames(self) -> bool:
        """Switch an env made without a render mode that supports frames (its metadata says so) to them: the
        env itself, else the raw env under PettingZoo's wrappers (a converted turn-based game's render
        mode cannot be set on the converter)."""
        switched = False
        for obj in (self.env, getattr(self.env, "unwrapped", None)):
            try:
                obj.render_mode = "rgb_array"  # type: ignore[union-attr]
                switched = True
            except AttributeError:
                continue
        return switched

    def _state_view(self) -> np.ndarray | None:
        if not self._last_obs:
            return None
        rows = []
        labels = entry_labels(self._fields)  # --obs-fields name the attacker's entries (the victim's if as wide)
        for agent, role, space in ((self.attacker_agent, "attacker", self.attacker_observation_space),
                                   (self.victim_agent, "victim", self.victim_observation_space)):
            last = self._last.get(agent, {})
            status = "done" if agent not in self._live else "playing"
            obs = self._last_obs[agent]
            rows.append((f"{role} {agent}: reward {float(last.get('reward', 0.0)):+.3g}, {status}",
                         obs, space, STATE_COLOURS[role],
                         labels if labels is not None and len(labels) == np.asarray(obs).size else None))
        return state_frame(f"{self.name}  step {self.t}", rows)

    def close(self) -> None:
        self.env.close()



def entry_labels(fields: list[tuple[str, int, str]] | None) -> list[str] | None:
    """One label per observation entry from the game's field names (``pos[0]``, ``pos[1]`` for a width of 2)."""
    if fields is None:
        return None
    return [name if width == 1 else f"{name}[{i}]" for name, width, _ in fields for i in range(width)]


StateRow = tuple[str, np.ndarray, gym.spaces.Space, tuple[int, int, int], "list[str] | None"]


def state_frame(title: str, rows: Sequence[StateRow], width: int = 320) -> np.ndarray:
    """A frame for games that draw none: per agent, its label and a bar per observation entry.

    Each bar shows where the entry lies in its bounds (a Box's low..high, else squashed by
    tanh), from the centre line; the first 48 entries of each observation are drawn, each
    with its name when the row carries entry labels (``--obs-fields``).
    """
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default()
    labelled = any(r[4] for r in rows)
    bar_h, max_bars, pad = (10 if labelled else 5), 48, 6
    width = width + (110 if labelled else 0)
    heights = [14 + min(len(r[1]), max_bars) * (bar_h + 1) + pad for r in rows]
    img = Image.new("RGB", (width, 16 + sum(heights)), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    draw.text((4, 2), title, fill=(20, 20, 20), font=font)
    left = 110 if labelled else 0
    y, mid, half = 16, left + (width - left) // 2, (width - left) // 2 - 8
    for (label, obs, space, colour, names), h in zip(rows, heights, strict=True):
        draw.text((4, y), label, fill=colour, font=font)
        low = np.asarray(getattr(space, "low", np.full(len(obs), -np.inf)), np.float64).reshape(-1)
        high = np.asarray(getattr(space, "high", np.full(len(obs), np.inf)), np.float64).reshape(-1)
        x = np.asarray(obs, np.float64).reshape(-1)
        bounded = np.isfinite(low) & np.isfinite(high) & (high > low)
        centre = np.where(bounded, (low + high) / 2, 0.0)
        scale = np.where(bounded, (high - low) / 2, 1.0)
        val = np.where(bounded, (x - centre) / scale, np.tanh(x))
        val = np.clip(np.nan_to_num(val), -1.0, 1.0)
        top = y + 14
        draw.line([(mid, top), (mid, top + min(len(x), max_bars) * (bar_h + 1))], fill=(180, 180, 180))
        for i, v in enumerate(val[:max_bars]):
            yy = top + i * (bar_h + 1)
            x0, x1 = sorted((mid, mid + int(round(v * half))))
            draw.rectangle([x0, yy, max(x1, x0 + 1), yy + bar_h - 1], fill=colour)
            if names:
                draw.text((4, yy - 1), names[i][:18], fill=(60, 60, 60), font=font)
        y += h
    return np.asarray(img)
