"""``sb3:PATH``: any stable-baselines3 model file as a victim, with its VecNormalize statistics."""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError

_ALGOS = ("PPO", "A2C", "SAC", "TD3", "DDPG", "DQN")


def _algo_of(path: Path) -> str:
    """The algorithm class named inside an SB3 zip (its policy class's module tells)."""
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as exc:
        raise ArcsError(f"{path} is not a stable-baselines3 model zip ({exc})") from None
    module = str(data.get("policy_class", {}).get(":serialized:", "")) + json.dumps(data.get("policy_class", ""))
    for algo in _ALGOS:
        if f"{algo.lower()}." in module.lower() or f"stable_baselines3.{algo.lower()}" in module.lower():
            return algo
    return "PPO"


def load_vecnormalize(path: Path) -> Any:
    """Unpickle a VecNormalize statistics file written by ``VecNormalize.save``."""
    try:
        with open(path, "rb") as f:
            obj = pickle.load(f)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError) as exc:
        raise ArcsError(f"cannot read VecNormalize statistics {path}: {exc}") from None
    if not hasattr(obj, "obs_rms"):
        raise ArcsError(f"{path} holds no VecNormalize statistics")
    return obj


class SB3Victim:
    """A victim that runs a stable-baselines3 model's ``predict`` on normalised observations."""

    def __init__(self, path: str | Path, norm_path: str | Path | None = None,
                 stochastic: bool = False, seed: int | None = None) -> None:
        import stable_baselines3 as sb3
        import torch

        path = Path(path)
        if not path.is_file():
            raise ArcsError(f"sb3 victim file {path} does not exist")
        cls = getattr(sb3, _algo_of(path))
        try:
            self.model = cls.load(path, device="cpu")
        except Exception as exc:  # SB3 raises many kinds on a bad file
            raise ArcsError(f"cannot load {path} as a stable-baselines3 {cls.__name__} model: {exc}") from None
        if norm_path is None:
            for cand in (path.with_name(path.stem + "_vecnormalize.pkl"), path.with_name("vecnormalize.pkl")):
                if cand.is_file():
                    norm_path = cand
                    break
        self.norm = load_vecnormalize(Path(norm_path)) if norm_path is not None else None
        self.name = f"sb3:{path}"
        self.stochastic = stochastic
        self.seed = seed
        torch.set_num_threads(1)

    def _normalise(self, obs: np.ndarray) -> np.ndarray:
        if self.norm is None or not self.norm.norm_obs:
            return obs
        rms = self.norm.obs_rms
        return np.clip((obs - rms.mean) / np.sqrt(rms.var + self.norm.epsilon),
                       -self.norm.clip_obs, self.norm.clip_obs).astype(np.float32)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.model.set_random_seed(seed)

    def act(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(self._normalise(obs), deterministic=not self.stochastic)
        return action

    def query(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(self._normalise(obs), deterministic=True)
        return action


def parse_sb3_spec(arg: str) -> tuple[str, str | None]:
    """``MODEL.zip`` or ``MODEL.zip?norm=STATS.pkl`` -> (model path, stats path or None)."""
    if "?norm=" in arg:
        model, norm = arg.split("?norm=", 1)
        return model, norm
    return arg, None
