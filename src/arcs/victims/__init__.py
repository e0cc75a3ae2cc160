"""Victims: fixed policies behind one interface, loaded by scheme.

``builtin:NAME`` (shipped with arcs), ``sb3:PATH[?norm=STATS.pkl]`` (a
stable-baselines3 model), ``random``, ``zero``; game families add their own
schemes (``zoo:``, ``rule:``) with :func:`register_scheme`.
"""

from __future__ import annotations

from collections.abc import Callable

from arcs.errors import ArcsError
from arcs.games.base import Game
from arcs.registry import Registry
from arcs.victims.base import RandomVictim, Victim, ZeroVictim
from arcs.victims.files import builtin_dir, builtin_names, check_obs_dim
from arcs.victims.mlp import MLPPolicy, MLPVictim
from arcs.victims.qnet import load_dqn_victim

SchemeLoader = Callable[[str, Game, bool, "int | None"], Victim]
SCHEMES: Registry[SchemeLoader] = Registry("victim scheme")


def register_scheme(name: str, summary: str, loader: SchemeLoader) -> None:
    """Register a victim scheme: ``loader(argument, game, stochastic, seed) -> Victim``."""
    SCHEMES.register(name, summary, lambda: loader)


def _mlp_victim(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    policy = MLPPolicy.load(builtin_dir() / f"{arg}.npz")
    check_obs_dim(policy.obs_dim, game, f"builtin:{arg}")
    return MLPVictim(policy, f"builtin:{arg}", stochastic, seed)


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


def _sb3(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
    from arcs.victims.sb3 import SB3Victim, parse_sb3_spec

    model, norm = parse_sb3_spec(arg)
    victim = SB3Victim(model, norm, stochastic, seed)
    shape = victim.model.observation_space.shape
    if shape is not None and len(shape) == 1:
        check_obs_dim(shape[0], game, victim.name)
    return victim


register_scheme("builtin", "victims trained and shipped by arcs: builtin:NAME", _builtin)
register_scheme("sb3", "a stable-baselines3 model: sb3:MODEL.zip[?norm=VECNORMALIZE.pkl]", _sb3)
register_scheme("random", "uniformly random actions", lambda a, g, s, seed: RandomVictim(g.victim_action_space, seed))
register_scheme("zero", "the zero action every step", lambda a, g, s, seed: ZeroVictim(g.victim_action_space))


def _lazy_scheme(module: str, attr: str, extra: str) -> SchemeLoader:
    def load(arg: str, game: Game, stochastic: bool, seed: int | None) -> Victim:
        import importlib

        try:
            fn = getattr(importlib.import_module(module), attr)
        except ImportError as exc:
            raise ArcsError(f"this victim scheme needs the optional '{extra}' dependencies "
                            f"({exc.name} is missing): pip install 'arcs[{extra}]'") from exc
        return fn(arg, game, stochastic, seed)

    return load


register_scheme("zoo", "original agent-zoo victims (MuJoCo games): zoo:GAME:vN or zoo:PATH.pkl",
                _lazy_scheme("arcs.victims.zoo", "load_zoo_victim", "mujoco"))
register_scheme("rule", "rule-based drivers for the highway games: rule:idm",
                _lazy_scheme("arcs.victims.rule", "load_rule_victim", "highway"))


def load_victim(spec: str | None, game: Game, stochastic: bool = False, seed: int | None = None) -> Victim:
    """Load the victim named ``spec`` (``None`` = the game's default victim) for ``game``."""
    spec = spec or game.default_victim
    scheme, _, arg = spec.partition(":")
    loader = SCHEMES.get(scheme)
    if scheme in ("builtin", "sb3") and not arg:
        raise ArcsError(f"victim {spec!r} needs an argument, e.g. {scheme}:NAME")
    return loader(arg, game, stochastic, seed)


__all__ = ["BUILTIN_KINDS", "SCHEMES", "MLPPolicy", "MLPVictim", "RandomVictim", "Victim", "ZeroVictim", "builtin_dir",
           "builtin_names", "check_obs_dim", "load_victim", "register_scheme"]
