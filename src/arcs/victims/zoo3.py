"""``zoo3:FOLDER``: an agent trained with rl-baselines3-zoo, from its run folder.

rl-baselines3-zoo writes a run as::

    FOLDER/                      e.g. logs/ppo/CartPole-v1_1/
        <ENV_ID>.zip             the final model (what ``rl_zoo3.enjoy`` loads by default)
        best_model.zip           the best evaluation checkpoint (``enjoy --load-best``)
        <ENV_ID>/args.yml        the command line, ``algo`` among it
        <ENV_ID>/config.yml      the hyperparameters, ``normalize`` and ``frame_stack`` among them
        <ENV_ID>/vecnormalize.pkl  the VecNormalize statistics, when ``normalize`` was set

Spec: ``zoo3:FOLDER[?model=best|last|FILE.zip][&env=ENV_ID][&algo=NAME]``.  As in
rl-zoo3, the default model is ``<ENV_ID>.zip``; arcs falls back to ``best_model.zip``
(with a warning) when a run has only that.  FOLDER may also be the ``<ENV_ID>/``
sub-folder itself.  ``env=`` picks the sub-folder when there are several.

The algorithm is ``args.yml``'s ``algo`` (``algo=`` overrides it; without either it is
read from the zip).  ``config.yml``'s ``normalize`` (a bool, a dict, or a string such
as ``"dict(norm_obs=True, norm_reward=False)"``) decides, as in rl-zoo3, whether the
statistics are applied; when it is set and the statistics are missing the victim is
refused rather than run on raw observations.  The observation transform's ``norm_obs``,
``epsilon`` and ``clip_obs`` are those pickled in the statistics (what rl-zoo3's
``VecNormalize.load`` restores), ``normalize_kwargs`` filling in any the file lacks.
``frame_stack`` is applied (normalise, then stack, as rl-zoo3 does); ``env_wrapper``
and ``vec_env_wrapper`` are not (a wrapper that changes the spaces makes the victim
fail the space check, with a message that names the wrapper).

YAML files are read with a safe loader that understands the Python tags rl-zoo3's
``yaml.dump`` writes (``OrderedDict``, tuples) and keeps any other tagged value as
text; nothing in them is executed.  The VecNormalize file and the model zip are
pickles, as for ``sb3:``: load runs you trust.
"""

from __future__ import annotations

import ast
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from arcs.errors import ArcsError
from arcs.victims.files import check_spaces
from arcs.victims.sb3 import (
    ObsNormaliser,
    SB3Victim,
    algo_class,
    detect_algo,
    load_model,
    load_vecnormalize,
    parse_options,
)

VECNORM_NAMES = ("vecnormalize.pkl", "vec_normalize.pkl")  # rl-zoo3's run folder / its Hub repos
OPTIONS = ("model", "env", "algo")


class _ZooYamlLoader(yaml.SafeLoader):
    """A safe YAML loader for rl-zoo3's ``args.yml`` / ``config.yml``."""


def _pairs_to_dict(pairs: Any) -> dict[str, Any]:
    try:
        return {k: v for k, v in (pairs or [])}
    except (TypeError, ValueError):
        raise yaml.constructor.ConstructorError(None, None, "expected a list of [key, value] pairs") from None


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
    # yaml.dump(OrderedDict) writes ``!!python/object/apply:collections.OrderedDict`` and its one
    # argument, a list of [key, value] pairs; the long form puts that list under ``args:``
    if isinstance(node, yaml.SequenceNode):
        args = loader.construct_sequence(node, deep=True)
    elif isinstance(node, yaml.MappingNode):
        args = loader.construct_mapping(node, deep=True).get("args", [])
    else:
        args = []
    return _pairs_to_dict(args[0] if args else [])


def _opaque(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Any:
    """Any other Python tag: its scalar text, its single string argument, or ``<suffix>``."""
    if isinstance(node, yaml.ScalarNode):
        return loader.construct_scalar(node) or suffix
    value = (loader.construct_sequence(node, deep=True) if isinstance(node, yaml.SequenceNode)
             else loader.construct_mapping(node, deep=True).get("args"))
    if isinstance(value, list) and len(value) == 1 and isinstance(value[0], str):
        return value[0]  # e.g. a str subclass such as huggingface_sb3's EnvironmentName
    return f"<{suffix}>"


_ZooYamlLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)
_ZooYamlLoader.add_constructor("tag:yaml.org,2002:python/tuple",
                               lambda loader, node: tuple(loader.construct_sequence(node, deep=True)))
_ZooYamlLoader.add_multi_constructor("tag:yaml.org,2002:python/", _opaque)


def read_zoo_yaml(path: Path | None) -> dict[str, Any]:
    """An rl-zoo3 YAML file as a dict (``{}`` for ``None``)."""
    if path is None:
        return {}
    try:
        value = yaml.load(path.read_text(), Loader=_ZooYamlLoader)  # a SafeLoader subclass
    except (OSError, yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ArcsError(f"cannot read {path}: {str(exc).splitlines()[0]}") from None
    if value is None:
        return {}
    if isinstance(value, list):  # a bare list of [key, value] pairs
        value = _pairs_to_dict(value)
    if not isinstance(value, dict):
        raise ArcsError(f"{path} is not an rl-baselines3-zoo settings file (a mapping)")
    return value


def _kwargs_text(text: str, where: str) -> Any:
    """``"dict(a=1)"``, ``"{'a': 1}"`` or ``"True"`` read as literals (rl-zoo3 would ``eval`` it)."""
    try:
        tree = ast.parse(text.strip(), mode="eval").body
        if isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id == "dict" \
                and not tree.args and all(kw.arg for kw in tree.keywords):
            return {kw.arg: ast.literal_eval(kw.value) for kw in tree.keywords}
        return ast.literal_eval(tree)
    except (SyntaxError, ValueError) as exc:
        raise ArcsError(f"cannot read normalize setting {text!r} in {where} ({exc}); arcs reads literals "
                        "only, e.g. \"dict(norm_obs=True, norm_reward=False)\"") from None


def normalize_settings(config: dict[str, Any], where: str = "config.yml") -> tuple[bool, dict[str, Any]]:
    """(whether VecNormalize statistics are used, the normalize kwargs) from an rl-zoo3 config."""
    raw = config.get("normalize", False)
    kwargs = dict(config.get("normalize_kwargs") or {})
    if isinstance(raw, str):
        raw = _kwargs_text(raw, where)
    if isinstance(raw, dict):
        return True, {**raw, **kwargs}
    return bool(raw), kwargs


@dataclass
class ZooRun:
    """The files of one trained agent, wherever they came from (a zoo run folder, a Hub repo)."""

    name: str
    model_path: Path
    config_path: Path | None = None
    args_path: Path | None = None
    vecnorm_path: Path | None = None
    args_name_the_model: bool = True  # False: args.yml belongs to another zip of the repo; its algo is not used
    config: dict[str, Any] = field(default_factory=dict)
    args: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.config = read_zoo_yaml(self.config_path)
        self.args = read_zoo_yaml(self.args_path)


def build_victim(run: ZooRun, game: Any, stochastic: bool = False, seed: int | None = None,
                 algo: str | None = None) -> SB3Victim:
    """The SB3 victim of ``run`` for ``game``: algorithm, normalisation and frame stacking as in rl-zoo3."""
    if algo is None and run.args.get("algo") and run.args_name_the_model:
        algo = str(run.args["algo"])
        try:
            seen = detect_algo(run.model_path)
        except ArcsError:
            seen = None
        if seen is not None and algo_class(algo).__name__ != seen:
            warnings.warn(f"victim {run.name}: args.yml says algo {algo} but the model zip looks like {seen}; "
                          f"loading it as {algo} (pass ?algo=NAME to choose)", stacklevel=2)
    model = load_model(run.model_path, algo)
    if run.config_path is not None:
        use_stats, kwargs = normalize_settings(run.config, str(run.config_path))
    else:  # no config (e.g. a huggingface_sb3 upload): statistics are used when they are there
        use_stats, kwargs = run.vecnorm_path is not None, {}
    norm = None
    if use_stats:
        if run.vecnorm_path is None:
            raise ArcsError(f"victim {run.name} was trained on normalised observations ({run.config_path} sets "
                            f"normalize: {run.config.get('normalize')!r}) but its {VECNORM_NAMES[0]} is missing; "
                            "without it the policy would see raw observations")
        norm = ObsNormaliser.from_vecnormalize(load_vecnormalize(run.vecnorm_path), run.vecnorm_path, kwargs)
    stack = int(run.config.get("frame_stack", 0) or 0)
    obs_space, hints = model.observation_space, []
    if stack > 1:
        hints.append(f"the zoo config stacks {stack} frames")
        shape = obs_space.shape
        if isinstance(obs_space, gym.spaces.Box) and shape is not None and len(shape) == 1 and shape[0] % stack == 0:
            obs_space = gym.spaces.Box(-np.inf, np.inf, (shape[0] // stack,), np.float32)  # one frame
    wrappers = [f"{k} {run.config[k]}" for k in ("env_wrapper", "vec_env_wrapper") if run.config.get(k)]
    if wrappers:
        hints.append(f"it was trained inside {' and '.join(wrappers)}, which arcs does not apply")
    check_spaces(run.name, game, obs_space, model.action_space, "; ".join(hints))
    if wrappers:
        warnings.warn(f"victim {run.name} was trained inside {' and '.join(wrappers)}; arcs feeds it the game's "
                      "observations directly", stacklevel=2)
    return SB3Victim(model, run.name, norm, stochastic, seed, frame_stack=stack,
                     action_space=game.victim_action_space)


def _first_file(folder: Path, names: tuple[str, ...]) -> Path | None:
    return next((folder / n for n in names if (folder / n).is_file()), None)


def find_run(arg: str, opts: dict[str, str]) -> ZooRun:
    """The :class:`ZooRun` of a zoo run folder (see the module docstring for the layout)."""
    folder = Path(arg).expanduser()
    if not folder.is_dir():
        raise ArcsError(f"zoo3 victim folder {folder} does not exist (zoo3:FOLDER names an rl-baselines3-zoo "
                        "run folder, e.g. logs/ppo/CartPole-v1_1)")
    if "env" in opts:
        stats = folder / opts["env"]
        if not stats.is_dir():
            raise ArcsError(f"zoo3 run folder {folder} has no {opts['env']}/ sub-folder")
    elif _first_file(folder, ("config.yml", "args.yml")) is not None:  # pointed at <ENV_ID>/ itself
        stats, folder = folder, folder.parent
    else:
        runs = sorted(d for d in folder.iterdir() if d.is_dir() and _first_file(d, ("config.yml", "args.yml")))
        if not runs:
            raise ArcsError(f"{folder} is not an rl-baselines3-zoo run folder: it has no <ENV_ID>/config.yml "
                            "or <ENV_ID>/args.yml (for a bare model zip use sb3:MODEL.zip)")
        if len(runs) > 1:
            raise ArcsError(f"{folder} holds runs for several environments ({', '.join(r.name for r in runs)}); "
                            f"pick one: zoo3:{arg}?env=NAME")
        stats = runs[0]
    env_id = stats.name
    choice = opts.get("model")
    if choice in (None, "last", "final"):
        model = folder / f"{env_id}.zip"
        if choice is None and not model.is_file() and (folder / "best_model.zip").is_file():
            warnings.warn(f"zoo3 run {folder} has no final model {model.name}; using best_model.zip", stacklevel=3)
            model = folder / "best_model.zip"
    elif choice == "best":
        model = folder / "best_model.zip"
    else:
        model = Path(choice).expanduser()
        model = model if model.is_absolute() else folder / model
        model = model if model.suffix == ".zip" else model.with_name(model.name + ".zip")
    if not model.is_file():
        zips = sorted(p.name for p in folder.glob("*.zip"))
        raise ArcsError(f"zoo3 run {folder} has no model {model.name}; it has: {', '.join(zips) or 'no .zip files'}"
                        " (pick one with ?model=best or ?model=FILE.zip)")
    return ZooRun(f"zoo3:{arg}", model, _first_file(stats, ("config.yml",)), _first_file(stats, ("args.yml",)),
                  _first_file(stats, VECNORM_NAMES))


def load_zoo3_victim(arg: str, game: Any, stochastic: bool = False, seed: int | None = None) -> SB3Victim:
    """``zoo3:FOLDER[?model=...][&env=...][&algo=...]`` for ``game``."""
    folder, opts = parse_options(arg, OPTIONS, "zoo3")
    if not folder:
        raise ArcsError("victim zoo3: needs a folder, e.g. zoo3:logs/ppo/CartPole-v1_1")
    run = find_run(folder, opts)
    run.name = f"zoo3:{arg}"
    return build_victim(run, game, stochastic, seed, opts.get("algo"))
