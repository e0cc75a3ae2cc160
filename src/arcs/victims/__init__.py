"""Victims: fixed policies behind one interface, loaded by scheme.

``builtin:NAME`` (shipped with arcs), ``npz:PATH`` (a file in that format),
``sb3:PATH[?norm=STATS.pkl]`` (a
stable-baselines3 or sb3-contrib model), ``random``, ``zero``; game families add
their own schemes (``zoo:``, ``rule:``) with :func:`register_scheme`.  Policies
from the wider RL ecosystem: ``py:MODULE:ATTR`` (any Python callable),
``zoo3:FOLDER`` (an rl-baselines3-zoo run) and ``hf:ORG/REPO`` (a Hugging Face
Hub model).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import Game
from arcs.games.masks import mask_size
from arcs.registry import Registry
from arcs.victims.base import RandomVictim, Victim, ZeroVictim
from arcs.victims.files import builtin_dir, builtin_names, check_obs_dim, check_spaces
from arcs.victims.mlp import MLPPolicy, MLPVictim
from arcs.victims.qnet import load_dqn_victim, qnet_file_victim

SchemeLoader = Callable[[str, Game, bool, "int | None"], Victim]
SCHEMES: Registry[SchemeLoader] = Registry("victim scheme")


def register_scheme(name: str, summary: str, loader: SchemeLoader) -> None:
    """Register a victim scheme: ``loader(argument, game, stochastic, seed) -> Victim``."""
    SCHEMES.register(name, summary, lambda: loader)


def _mlp_file_victim(path: Path, name: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    """The MLP victim in ``path`` (the ``.npz`` format), checked against ``game``'s spaces."""
    policy = MLPPolicy.load(path)
    actions = gym.spaces.Box(np.broadcast_to(policy.low, (policy.action_dim,)).astype(np.float32),
                             np.broadcast_to(policy.high, (policy.action_dim,)).astype(np.float32))
    check_obs_dim(policy.obs_dim, game, name, actions)
    return MLPVictim(policy, name, stochastic, seed)


def _mlp_victim(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    return _mlp_file_victim(builtin_dir() / f"{arg}.npz", f"builtin:{arg}", game, stochastic, seed)


# ``builtin:`` files dispatch on their ``meta["kind"]``: one line per kind of shipped victim.
BUILTIN_KINDS: dict[str, SchemeLoader] = {"mlp": _mlp_victim, "qnet": load_dqn_victim}


def _builtin(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    path = builtin_dir() / f"{arg}.npz"
    if not path.is_file():
        raise ArcsError(f"no built-in victim {arg!r}; shipped: {', '.join(builtin_names()) or 'none'} "
                        "(re-train with scripts/train_builtin_victims.py)")
    kind = MLPPolicy.load(path).meta.get("kind", "mlp")
    if kind not in BUILTIN_KINDS:
        raise ArcsError(f"{path} holds a victim of unknown kind {kind!r}; known: {', '.join(BUILTIN_KINDS)}")
    return BUILTIN_KINDS[kind](arg, game, stochastic, seed)


def _npz(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    """``npz:PATH``: a numpy MLP victim file anywhere (what ``arcs harden`` writes; builtin:'s format), a
    Gaussian policy or a Q-network by its ``meta["kind"]``."""
    path = Path(arg).expanduser()
    if MLPPolicy.load(path).meta.get("kind") == "qnet":
        return qnet_file_victim(path, f"npz:{arg}", game, stochastic, seed)
    return _mlp_file_victim(path, f"npz:{arg}", game, stochastic, seed)


def _sb3(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    from arcs.victims.sb3 import load_sb3_victim

    return load_sb3_victim(arg, game, stochastic, seed)


register_scheme("builtin", "victims trained and shipped by arcs: builtin:NAME", _builtin)
register_scheme("sb3", "a stable-baselines3 / sb3-contrib model: sb3:MODEL.zip[?norm=VECNORMALIZE.pkl][&algo=NAME]",
                _sb3)
register_scheme("npz", "a numpy MLP victim file (the built-in victims' format, what arcs harden writes): npz:PATH.npz",
                _npz)
register_scheme("random", "uniformly random actions (legal moves, in a game with masks)",
                lambda a, g, s, seed: RandomVictim(g.victim_action_space, seed, mask_size(g, "victim")))
register_scheme("zero", "the zero action every step (the lowest legal move, in a game with masks)",
                lambda a, g, s, seed: ZeroVictim(g.victim_action_space, mask_size(g, "victim")))


def _lazy_scheme(module: str, attr: str, extra: str | None = None) -> SchemeLoader:
    """A loader that imports ``module`` on first use; with ``extra``, a failed import names its pip extra."""

    def load(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
        import importlib

        try:
            fn = getattr(importlib.import_module(module), attr)
        except ImportError as exc:
            if extra is None:
                raise
            raise ArcsError(f"this victim scheme needs the optional '{extra}' dependencies "
                            f"({exc.name} is missing): pip install 'arcs[{extra}]'") from exc
        return fn(arg, game, stochastic, seed)

    return load


register_scheme("zoo", "original agent-zoo victims (MuJoCo games), named as `arcs zoo list` prints them: "
                "zoo:GAME/ROLE:vN (zoo:GAME:vN is the game's victim role), or zoo:PATH.pkl",
                _lazy_scheme("arcs.victims.zoo", "load_zoo_victim", "mujoco"))
register_scheme("rule", "rule-based drivers for the highway games: rule:idm",
                _lazy_scheme("arcs.victims.rule", "load_rule_victim", "highway"))
register_scheme("py", "any Python callable obs -> action (a class is instantiated; reset() makes it stateful): "
                "py:package.module:attr or py:FILE.py:attr", _lazy_scheme("arcs.victims.python", "load_python_victim"))
register_scheme("minimax", "a search player for PettingZoo's classic boards: minimax[:DEPTH] (Connect Four, depth "
                "2 by default; tic-tac-toe, perfect play)", _lazy_scheme("arcs.victims.boards", "load_minimax_victim"))
register_scheme("zoo3", "an rl-baselines3-zoo run folder (FOLDER/<ENV_ID>.zip, FOLDER/<ENV_ID>/config.yml): "
                "zoo3:FOLDER[?model=best|FILE.zip][&env=ENV_ID][&algo=NAME]",
                _lazy_scheme("arcs.victims.zoo3", "load_zoo3_victim"))
register_scheme("hf", "a Hugging Face Hub SB3 / rl-zoo3 model, needs the hf extra: hf:ORG/REPO[?file=NAME.zip] "
                "(ORG/REPO@REVISION for a branch, tag or commit)", _lazy_scheme("arcs.victims.hf", "load_hf_victim", "hf"))


def load_victim(spec: str | None, game: Game, stochastic: bool = False, seed: int | None = None) -> Victim:
    """Load the victim named ``spec`` (``None`` = the game's default victim) for ``game``."""
    spec = spec or game.default_victim
    scheme, _, arg = spec.partition(":")
    loader = SCHEMES.get(scheme)
    if scheme in ("builtin", "sb3", "npz") and not arg:
        raise ArcsError(f"victim {spec!r} needs an argument, e.g. {scheme}:NAME")
    return loader(arg, game, stochastic, seed)


__all__ = ["BUILTIN_KINDS", "SCHEMES", "MLPPolicy", "MLPVictim", "RandomVictim", "Victim", "ZeroVictim", "builtin_dir",
           "builtin_names", "check_obs_dim", "check_spaces", "load_victim", "register_scheme"]
