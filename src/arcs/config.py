"""Typed configurations, loadable from YAML/JSON and saved into every run folder."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError

VEC_ENVS = ("auto", "dummy", "shards")
# "auto" shards a training run of at least this many steps (a shard process takes ~1 s to start)
AUTO_SHARD_STEPS = 50_000


@dataclass
class PPOConfig:
    """PPO settings; the defaults are the paper's (Appendix E)."""

    learning_rate: float = 3e-4
    clip_range: float = 0.2
    n_steps: int = 2048  # rollout steps per environment per update (stable-baselines3 meaning)
    n_epochs: int = 4
    batch_size: int = 512
    n_envs: int = 8
    gamma: float = 0.99
    gae_lambda: float = 0.95
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    norm_obs: bool = True
    norm_reward: bool = True
    vec_env: str = "auto"  # auto, dummy (all envs in this process) or shards (one shard of envs per core)
    shards: int = 0  # processes of a sharded vector env (0: one per usable core, at most n_envs)

    def validate(self) -> None:
        for name in ("n_steps", "n_epochs", "batch_size", "n_envs"):
            if getattr(self, name) < 1:
                raise ArcsError(f"ppo.{name} must be at least 1, got {getattr(self, name)}")
        if not 0 < self.learning_rate < 1:
            raise ArcsError(f"ppo.learning_rate must be in (0, 1), got {self.learning_rate}")
        if self.vec_env == "subproc":  # the name of earlier versions (run folders of earlier versions)
            self.vec_env = "shards"
        if self.vec_env not in VEC_ENVS:
            raise ArcsError(f"ppo.vec_env must be one of {', '.join(VEC_ENVS)}, got {self.vec_env!r}")
        if self.shards < 0:
            raise ArcsError(f"ppo.shards must be 0 (one per core) or more, got {self.shards}")


@dataclass
class AttackConfig:
    """One attacker-training run: game, victim, method, budget, seed, evaluation."""

    game: str = "sumo2d"
    victim: str | None = None  # None = the game's default victim
    game_kwargs: dict[str, Any] = field(default_factory=dict)  # e.g. victim_agent of a PettingZoo game
    method: str = "baseline1"
    reward: str | None = None  # overrides the method's reward: a registered name or file:PATH
    steps: int = 300_000
    seed: int = 0
    victim_stochastic: bool = False
    eval_episodes: int = 200
    eval_seed: int = 10_000
    eval_deterministic: bool = True
    eval_workers: int = 0  # processes evaluating episode chunks (0: one per usable core; 1: this process only)
    checkpoint_every: int = 50_000
    eval_at: list[int] = field(default_factory=list)  # step counts where the attacker is kept and evaluated
    time_limit_s: float | None = None  # the run's wall-clock budget (--time-limit; a reward file sets a default)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    extra: dict[str, Any] = field(default_factory=dict)  # method-specific settings

    def validate(self) -> None:
        if self.steps < 1:
            raise ArcsError(f"--steps must be positive, got {self.steps}")
        if not 0 <= self.seed < 2 ** 31:
            raise ArcsError(f"--seed must be an integer from 0 to 2**31 - 1, got {self.seed}")
        if self.eval_episodes < 1:
            raise ArcsError(f"--eval-episodes must be positive, got {self.eval_episodes}")
        if self.checkpoint_every < 1:
            raise ArcsError(f"--checkpoint-every must be positive, got {self.checkpoint_every}")
        if self.time_limit_s is not None and not self.time_limit_s > 0:
            raise ArcsError(f"--time-limit must be positive, got {self.time_limit_s}")
        if any(not isinstance(m, int) or m < 1 for m in self.eval_at):
            raise ArcsError(f"eval_at must list positive step counts, got {self.eval_at!r}")
        self.ppo.validate()

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AttackConfig:
        d = dict(d)
        ppo = PPOConfig(**d.pop("ppo", {}))
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ArcsError(f"unknown config keys: {', '.join(sorted(unknown))}")
        return cls(ppo=ppo, **d)


def generated_code_time_limit(steps: int) -> float:
    """The default wall-clock budget of a run that trains on a reward file (generated code): 120 s plus
    10 ms per step, tens of times what an honest reward needs (the reward's share of a step is under
    10%, ``benchmarks/bench_reward_overhead.py``), so hostile code cannot hold a run for hours."""
    return 120.0 + 0.01 * steps


def load_config_file(path: str | Path) -> dict[str, Any]:
    """Read a YAML or JSON config file into a dict."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ArcsError(f"cannot read config file {path}: {exc.strerror}") from None
    if path.suffix in (".yaml", ".yml"):
        import yaml

        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ArcsError(f"config file {path} is not valid YAML: {exc}") from None
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ArcsError(f"config file {path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ArcsError(f"config file {path} must hold a mapping")
    return data
