"""The search's settings (saved as ``search.json`` in the search folder; resume re-reads them)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from arcs.config import PPOConfig
from arcs.errors import ArcsError
from arcs.llm.registry import LLMSettings


@dataclass
class SearchConfig:
    """Reward iteration optimisation (Algorithm 1, lines 1-11)."""

    game: str = "sumo2d"
    victim: str | None = None
    game_kwargs: dict[str, Any] = field(default_factory=dict)  # e.g. victim_agent of a PettingZoo game
    llm: str = "offline"  # offline | openai:MODEL | replay:RUN_DIR
    rounds: int = 4  # N_reward
    candidates: int = 4  # N_cand
    steps: int = 200_000  # training budget of each candidate
    # each round's candidates continue the incumbent's trained attacker instead of fresh ones (the paper
    # trains one policy through the reward iterations): round r's candidates have r x steps behind them
    chain: bool = False
    seed: int = 0
    checkpoints: int = 10  # feedback checkpoints per candidate
    max_regenerations: int = 2  # extra generation calls for a candidate whose answer is refused
    executor: str = "local"  # local | ray
    workers: int = 1
    ray_address: str | None = None  # None: start a local Ray instance
    candidate_timeout_s: float = 3600.0  # wall clock per candidate training (--time-limit): then it fails
    call_timeout_s: float = 1.0  # per compute() call during training
    candidate_memory_mb: int = 8192  # RLIMIT_AS of each candidate's process (0 = none)
    validation_timeout_s: float = 30.0
    validation_memory_mb: int = 1024
    victim_stochastic: bool = False
    unsafe_in_process: bool = False  # run generated code without the OS sandbox (--unsafe-in-process)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    llm_settings: LLMSettings = field(default_factory=LLMSettings)

    def validate(self) -> None:
        for name in ("rounds", "candidates", "steps", "checkpoints", "workers"):
            if getattr(self, name) < 1:
                raise ArcsError(f"search {name} must be at least 1, got {getattr(self, name)}")
        if self.max_regenerations < 0:
            raise ArcsError("max_regenerations must be >= 0")
        if self.executor not in ("local", "ray"):
            raise ArcsError(f"--executor must be 'local' or 'ray', got {self.executor!r}")
        self.ppo.validate()

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        if d["llm_settings"].get("api_key"):
            d["llm_settings"]["api_key"] = "***"  # never written to disk
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SearchConfig:
        d = dict(d)
        ppo = PPOConfig(**d.pop("ppo", {}))
        llm = LLMSettings(**d.pop("llm_settings", {}))
        if llm.api_key == "***":
            llm.api_key = None
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ArcsError(f"unknown search config keys: {', '.join(sorted(unknown))}")
        return cls(ppo=ppo, llm_settings=llm, **d)
