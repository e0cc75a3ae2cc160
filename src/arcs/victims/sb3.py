"""``sb3:PATH``: any stable-baselines3 or sb3-contrib model file as a victim, with its VecNormalize statistics.

Spec: ``sb3:MODEL.zip[?norm=VECNORMALIZE.pkl][&algo=NAME]``.  Without ``norm=`` the
statistics are looked for next to the model (``MODEL_vecnormalize.pkl``, then
``vecnormalize.pkl``).  Without ``algo=`` the algorithm is read from the zip itself
(:func:`detect_algo`); ``algo=`` takes a class name (``RecurrentPPO``) or an
rl-baselines3-zoo name (``ppo_lstm``).

This module also holds what the ``zoo3:`` and ``hf:`` schemes share: the algorithm
table, :func:`load_model`, :class:`ObsNormaliser` and :class:`SB3Victim`.
"""

from __future__ import annotations

import importlib
import json
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from arcs.errors import ArcsError
from arcs.victims.files import check_spaces, conform_action

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

# rl-baselines3-zoo's algorithm names -> (package, class).  Class names work as names too.
ALGOS: dict[str, tuple[str, str]] = {
    "a2c": ("stable_baselines3", "A2C"),
    "ddpg": ("stable_baselines3", "DDPG"),
    "dqn": ("stable_baselines3", "DQN"),
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "ars": ("sb3_contrib", "ARS"),
    "crossq": ("sb3_contrib", "CrossQ"),
    "qrdqn": ("sb3_contrib", "QRDQN"),
    "tqc": ("sb3_contrib", "TQC"),
    "trpo": ("sb3_contrib", "TRPO"),
    "ppo_lstm": ("sb3_contrib", "RecurrentPPO"),
    "ppo_mask": ("sb3_contrib", "MaskablePPO"),
}
_BY_NAME = {**ALGOS, **{cls.lower(): (pkg, cls) for pkg, cls in ALGOS.values()}}
CONTRIB_EXTRA = "contrib"
OFF_POLICY = {"DQN", "SAC", "TD3", "DDPG", "TQC", "QRDQN", "CrossQ"}

# What rl-zoo3's enjoy script also substitutes when loading: schedules pickled as lambdas by
# another Python version do not unpickle, and a victim never trains, so they are not needed.
CUSTOM_OBJECTS: dict[str, Any] = {
    "learning_rate": 0.0,
    "lr_schedule": lambda _: 0.0,
    "clip_range": lambda _: 0.0,
}


def algo_class(name: str) -> type[BaseAlgorithm]:
    """The algorithm class for an rl-zoo3 name or a class name (case-insensitive)."""
    try:
        package, cls = _BY_NAME[name.strip().lower()]
    except KeyError:
        known = ", ".join(sorted({*ALGOS, *(c for _, c in ALGOS.values())}, key=str.lower))
        raise ArcsError(f"unknown stable-baselines3 algorithm {name!r}; known: {known}") from None
    try:
        module = importlib.import_module(package)
    except ImportError as exc:
        if package == "sb3_contrib":
            raise ArcsError(f"{cls} models need sb3-contrib ({exc.name} is missing): "
                            f"pip install 'arcs[{CONTRIB_EXTRA}]'") from exc
        raise
    try:
        return getattr(module, cls)
    except AttributeError:
        raise ArcsError(f"this {package} has no {cls}; upgrade it: pip install -U {package.replace('_', '-')}") from None


def _read_data(path: Path) -> dict[str, Any]:
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ArcsError(f"{path} is not a stable-baselines3 model zip ({exc})") from None
    if not isinstance(data, dict):
        raise ArcsError(f"{path} is not a stable-baselines3 model zip (its data is not a mapping)")
    return data


def detect_algo(path: str | Path) -> str:
    """The algorithm class name of the model saved in ``path``, read from the zip's ``data``.

    SB3 does not store the algorithm itself; the policy class's module and the saved
    hyperparameters identify it: sb3-contrib's recurrent and maskable policies by module,
    the others by the attributes only their algorithm has (``n_epochs`` for PPO,
    ``cg_max_steps`` for TRPO, ``top_quantiles_to_drop_per_net`` for TQC, ...).
    """
    path = Path(path)
    data = _read_data(path)
    policy = data.get("policy_class")
    module = str(policy.get("__module__", "")) if isinstance(policy, dict) else ""
    if module.startswith("sb3_contrib.common.recurrent"):
        return "RecurrentPPO"
    if module.startswith("sb3_contrib.common.maskable"):
        return "MaskablePPO"
    has = data.__contains__
    if has("top_quantiles_to_drop_per_net"):
        return "TQC"
    if has("n_quantiles") and has("exploration_rate"):
        return "QRDQN"
    if has("exploration_rate"):
        return "DQN"
    if has("n_delta"):
        return "ARS"
    if has("cg_max_steps"):
        return "TRPO"
    if has("target_policy_noise"):  # DDPG is TD3 with no delay and no target noise clipping
        ddpg = data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0.0
        return "DDPG" if ddpg else "TD3"
    if has("target_entropy"):
        return "CrossQ" if module.startswith("sb3_contrib.crossq") or has("policy_delay") else "SAC"
    if has("n_epochs"):
        return "PPO"
    if has("vf_coef"):
        return "A2C"
    raise ArcsError(f"cannot tell which algorithm saved {path}; name it: sb3:{path}?algo=NAME "
                    f"(one of {', '.join(sorted(ALGOS))})")


def load_model(path: str | Path, algo: str | None = None) -> Any:
    """Load the SB3 / sb3-contrib model in ``path`` on the CPU (``algo``: a name, or detect it)."""
    path = Path(path)
    if not path.is_file():
        raise ArcsError(f"sb3 victim file {path} does not exist")
    name = algo or detect_algo(path)
    if algo is not None:
        _read_data(path)  # a clear error for a file that is no model at all
    cls = algo_class(name)
    kwargs: dict[str, Any] = {}
    if cls.__name__ in OFF_POLICY:  # no replay buffer of millions of transitions for a policy that only acts
        kwargs.update(buffer_size=1, optimize_memory_usage=False)
    try:
        return cls.load(path, device="cpu", custom_objects=dict(CUSTOM_OBJECTS), **kwargs)
    except Exception as exc:  # SB3 raises many kinds on a bad or foreign file
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ArcsError(f"cannot load {path} as a {cls.__name__} model: {msg}") from None


class _GymUnpickler(pickle.Unpickler):
    """Unpickles statistics saved under the old ``gym`` package as ``gymnasium`` objects."""

    def find_class(self, module: str, name: str) -> Any:
        if module == "gym" or module.startswith("gym."):
            module = "gymnasium" + module[3:]
        return super().find_class(module, name)


def load_vecnormalize(path: Path) -> Any:
    """Unpickle a VecNormalize statistics file written by ``VecNormalize.save``."""
    try:
        with open(path, "rb") as f:
            obj = _GymUnpickler(f).load()
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, ValueError, KeyError,
            TypeError) as exc:
        raise ArcsError(f"cannot read VecNormalize statistics {path}: {exc}") from None
    state = getattr(obj, "__dict__", {})  # not hasattr: an unpickled VecNormalize has no venv to ask
    if "obs_rms" not in state and "norm_obs" not in state:
        raise ArcsError(f"{path} holds no VecNormalize statistics")
    return obj


@dataclass(frozen=True)
class ObsNormaliser:
    """VecNormalize's observation transform, ``clip((obs - mean) / sqrt(var + epsilon), +-clip)``."""

    mean: np.ndarray
    var: np.ndarray
    epsilon: float = 1e-8
    clip_obs: float = 10.0

    @classmethod
    def from_vecnormalize(cls, vn: Any, path: Path | str = "", defaults: dict[str, Any] | None = None
                          ) -> ObsNormaliser | None:
        """The transform of a VecNormalize object, ``None`` when it does not normalise observations.

        Its own attributes win (they are what ``VecNormalize.load`` restores); ``defaults``
        (a zoo config's ``normalize_kwargs``) fill in any it lacks.
        """
        d = {"norm_obs": True, "epsilon": 1e-8, "clip_obs": 10.0, **(defaults or {})}
        if not getattr(vn, "norm_obs", d["norm_obs"]):
            return None
        rms = vn.obs_rms
        if isinstance(rms, dict):
            raise ArcsError(f"{path} normalises dictionary observations; arcs victims see flat vectors")
        return cls(np.asarray(rms.mean, dtype=np.float64), np.asarray(rms.var, dtype=np.float64),
                   float(getattr(vn, "epsilon", d["epsilon"])), float(getattr(vn, "clip_obs", d["clip_obs"])))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        out = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(out, -self.clip_obs, self.clip_obs).astype(np.float32)


class _PrivateRng:
    """The global torch / numpy generators SB3 samples from, swapped for the victim's own while it acts.

    A stochastic victim then draws from its own seeded stream and leaves the generators of
    everything else in the process (the attacker's own sampling above all) untouched.
    """

    def __init__(self, seed: int) -> None:
        import torch

        self.torch_state = torch.Generator().manual_seed(seed % 2**32).get_state()
        self.np_state = np.random.RandomState(seed % 2**32).get_state()
        self._saved: tuple[Any, Any] | None = None

    def __enter__(self) -> None:
        import torch

        self._saved = (torch.get_rng_state(), np.random.get_state())
        torch.set_rng_state(self.torch_state)
        np.random.set_state(self.np_state)

    def __exit__(self, *exc: object) -> None:
        import torch

        self.torch_state, self.np_state = torch.get_rng_state(), np.random.get_state()
        assert self._saved is not None
        torch.set_rng_state(self._saved[0])
        np.random.set_state(self._saved[1])


class SB3Victim:
    """A victim that runs an SB3 / sb3-contrib model's ``predict`` on normalised observations.

    Recurrent models (RecurrentPPO) keep their LSTM state for the episode: ``reset``
    clears it, ``act`` advances it, ``query`` reads it without advancing.  With
    ``frame_stack = n`` (rl-zoo3's ``frame_stack``), the last ``n`` normalised
    observations are concatenated as VecFrameStack does (zeros before the first),
    likewise kept by ``act`` and left alone by ``query``.  Actions are converted to
    ``action_space`` (the game's victim action space) when one is given.  A stochastic
    victim samples from its own generators, seeded by ``seed`` and reseeded by
    ``reset(seed)``; the process's global torch / numpy generators are left as they were.
    In a game with legal-move masks of ``mask`` moves (:mod:`arcs.games.masks`), a model
    whose ``predict`` takes ``action_masks`` (sb3-contrib's MaskablePPO) plays legal moves
    only; with ``strip_mask`` the model observes the observation without its mask (a model
    trained on the board alone, its masks given by an ``ActionMasker``).
    """

    def __init__(self, model: Any, name: str, norm: ObsNormaliser | None = None, stochastic: bool = False,
                 seed: int | None = None, *, frame_stack: int = 0, action_space: Any = None, mask: int = 0,
                 strip_mask: bool = False) -> None:
        import inspect

        import torch

        self.model = model
        self.name = name
        self.norm = norm
        self.stochastic = stochastic
        self.seed = seed
        self.frame_stack = int(frame_stack or 0)
        self.action_space = action_space
        self.recurrent = getattr(model.policy, "lstm_hidden_state_shape", None) is not None
        self._state: tuple[np.ndarray, ...] | None = None
        self._start = True
        self._frames: np.ndarray | None = None
        self._rng = _PrivateRng(seed) if stochastic and seed is not None else None
        self.mask, self.strip_mask = int(mask), bool(strip_mask and mask)
        takes_masks = "action_masks" in inspect.signature(model.predict).parameters
        self._masks: np.ndarray | None = None  # the legal moves of the observation being acted on
        self._masked = bool(self.mask) and takes_masks
        if self.frame_stack > 1:
            shape = model.observation_space.shape
            if shape is None or len(shape) != 1 or shape[0] % self.frame_stack:
                raise ArcsError(f"victim {name} stacks {self.frame_stack} frames, which arcs does for flat "
                                f"observations only (the model observes {model.observation_space})")
        torch.set_num_threads(1)

    def _normalise(self, obs: np.ndarray) -> np.ndarray:
        return self.norm(obs) if self.norm is not None else np.asarray(obs, dtype=np.float32)

    def _observe(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The model's input for ``obs`` and the frame stack it implies (not yet committed)."""
        if self.mask:
            from arcs.games.masks import legal

            self._masks = legal(obs, self.mask)
            if self.strip_mask:
                obs = np.asarray(obs)[..., :-self.mask]
        x = self._normalise(obs)
        if self.strip_mask and self.model.observation_space.shape:
            x = x.reshape(self.model.observation_space.shape)  # the board as the model saw it, e.g. 6 x 7 x 2
        if self.frame_stack <= 1:
            return x, None
        frames = self._frames if self._frames is not None else np.zeros(self.model.observation_space.shape,
                                                                         dtype=np.float32)
        frames = np.concatenate([frames[x.size:], x.reshape(-1)]).astype(np.float32)
        return frames, frames

    def _predict(self, x: np.ndarray, deterministic: bool) -> tuple[np.ndarray, Any]:
        if self._masked:
            return self.model.predict(x, deterministic=deterministic, action_masks=self._masks)
        if self.recurrent:
            return self.model.predict(x, state=self._state, episode_start=np.array([self._start]),
                                      deterministic=deterministic)
        return self.model.predict(x, deterministic=deterministic)

    def _out(self, action: np.ndarray) -> np.ndarray:
        return conform_action(action, self.action_space, self.name) if self.action_space is not None else action

    def reset(self, seed: int | None = None) -> None:
        self._state, self._start, self._frames = None, True, None
        if self.stochastic and seed is not None:
            self._rng = _PrivateRng(seed)
            self.model.action_space.seed(seed)  # DQN-style exploration samples from the space

    def act(self, obs: np.ndarray) -> np.ndarray:
        x, frames = self._observe(obs)
        if self.stochastic and self._rng is not None:
            with self._rng:
                action, state = self._predict(x, deterministic=False)
        else:
            action, state = self._predict(x, deterministic=not self.stochastic)
        if self.recurrent:
            self._state, self._start = state, False
        if frames is not None:
            self._frames = frames
        return self._out(action)

    def query(self, obs: np.ndarray) -> np.ndarray:
        x, _ = self._observe(obs)
        action, _ = self._predict(x, deterministic=True)  # the returned LSTM state is dropped
        return self._out(action)


def parse_options(arg: str, known: tuple[str, ...], scheme: str) -> tuple[str, dict[str, str]]:
    """``MAIN?k=v&k2=v2`` -> (MAIN, {k: v}); an unknown key raises naming the known ones."""
    main, sep, query = arg.partition("?")
    opts: dict[str, str] = {}
    if sep:
        for part in filter(None, query.split("&")):
            key, eq, value = part.partition("=")
            if key not in known or not eq or not value:
                raise ArcsError(f"bad option {part!r} in victim {scheme}:{arg}; options are "
                                + ", ".join(f"{k}=..." for k in known))
            opts[key] = value
    return main, opts


def parse_sb3_spec(arg: str) -> tuple[str, str | None]:
    """``MODEL.zip`` or ``MODEL.zip?norm=STATS.pkl`` -> (model path, stats path or None)."""
    model, opts = parse_options(arg, ("norm", "algo"), "sb3")
    return model, opts.get("norm")


def load_sb3_victim(arg: str, game: Any, stochastic: bool = False, seed: int | None = None) -> SB3Victim:
    """``sb3:MODEL.zip[?norm=STATS.pkl][&algo=NAME]`` for ``game`` (spaces checked against its victim's)."""
    model_path, opts = parse_options(arg, ("norm", "algo"), "sb3")
    path = Path(model_path).expanduser()
    if not path.is_file():
        raise ArcsError(f"sb3 victim file {path} does not exist")
    model = load_model(path, opts.get("algo"))
    norm_path: Path | None = Path(opts["norm"]).expanduser() if "norm" in opts else None
    if norm_path is None:
        for cand in (path.with_name(path.stem + "_vecnormalize.pkl"), path.with_name("vecnormalize.pkl")):
            if cand.is_file():
                norm_path = cand
                break
    norm = None
    if norm_path is not None:
        norm = ObsNormaliser.from_vecnormalize(load_vecnormalize(norm_path), norm_path)
    name = f"sb3:{model_path}"
    from arcs.games.masks import mask_size

    mask = mask_size(game, "victim")
    seen = int(np.prod(getattr(model.observation_space, "shape", None) or (0,)))
    strip = bool(mask) and seen == int(np.prod(game.victim_observation_space.shape)) - mask
    check_spaces(name, game, None if strip else model.observation_space, model.action_space)
    return SB3Victim(model, name, norm, stochastic, seed, action_space=game.victim_action_space, mask=mask,
                     strip_mask=strip)
