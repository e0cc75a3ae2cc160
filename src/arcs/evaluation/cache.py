"""The reference attackers' results, kept between runs (they depend on nothing a run trains).

A reference (zero, random, the benign car) played against a victim over the
same episodes and seeds always gives the same result, so every run after the
first reads it from the cache instead of replaying hundreds of episodes.  The
key holds the game and its settings (and, for a ``package.module:factory`` game, the
size and time of its module), the victim (and the size and time of its files), the reference, the episode count and seed, and a digest of the
installed package (its code and shipped victim files): any change to the
package, the victim or the settings misses the cache.

The cache lives in ``$ARCS_CACHE_DIR`` (default ``$XDG_CACHE_HOME/arcs`` or
``~/.cache/arcs``); ``ARCS_CACHE_DIR=off`` turns it off.  A damaged entry is
recomputed and overwritten.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

from arcs.evaluation.evaluate import EvalResult
from arcs.train.attacker_env import EnvSpec

OFF = ("off", "0", "none", "")


def cache_dir() -> Path | None:
    """Where cached results live (None: caching is off)."""
    env = os.environ.get("ARCS_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in OFF else Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "arcs"


@cache
def package_digest() -> str:
    """sha256 of the installed package's code and data files (names and contents)."""
    import arcs

    root = Path(arcs.__file__).resolve().parent
    h = hashlib.sha256(arcs.__version__.encode())
    for p in sorted(root.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def _files_of(victim: str) -> list[list[Any]]:
    """(path, size, mtime) of the files a victim spec names (``scheme:PATH``, folders walked), and the
    zoo folder of ``zoo:`` victims."""
    out: list[list[Any]] = []
    _, _, rest = victim.partition(":")
    paths = [Path(rest)] if rest else []
    if victim.startswith("zoo:") and os.environ.get("ARCS_ZOO_DIR"):
        paths.append(Path(os.environ["ARCS_ZOO_DIR"]))
    for path in paths:
        try:
            files = [path] if path.is_file() else sorted(q for q in path.rglob("*") if q.is_file()) \
                if path.is_dir() else []
        except OSError:
            files = []
        for f in files[:1000]:
            st = f.stat()
            out.append([str(f.resolve()), st.st_size, st.st_mtime_ns])
    return out


def _game_files(game: str) -> list[list[Any]]:
    """(path, size, mtime) of the module of a ``package.module:factory`` game (the user's code)."""
    if ":" not in game:
        return []  # a registered game: the package digest covers it
    import importlib.util

    try:
        found = importlib.util.find_spec(game.split(":", 1)[0])
    except (ImportError, ValueError):
        return []
    if found is None or not found.origin or not Path(found.origin).is_file():
        return []
    st = Path(found.origin).stat()
    return [[str(Path(found.origin).resolve()), st.st_size, st.st_mtime_ns]]


def reference_key(spec: EnvSpec, reference: str, episodes: int, seed: int) -> dict[str, Any]:
    """Everything a reference result depends on."""
    victim = spec.victim or spec.make_game().default_victim
    return {"package": package_digest(), "game": spec.game, "game_files": _game_files(spec.game),
            "game_kwargs": spec.game_kwargs, "victim": victim,
            "victim_files": _files_of(victim), "victim_stochastic": spec.victim_stochastic,
            "reference": reference, "episodes": episodes, "seed": seed}


def cached_result(key: dict[str, Any], compute: Callable[[], EvalResult]) -> tuple[EvalResult, bool]:
    """The result stored under ``key``, else ``compute()`` stored there; and whether it was stored."""
    folder = cache_dir()
    text = json.dumps(key, sort_keys=True, default=str)
    path = folder / "references" / f"{hashlib.sha256(text.encode()).hexdigest()[:32]}.json" if folder else None
    if path is not None and path.is_file():
        try:
            saved = json.loads(path.read_text())
            if saved.get("key") == json.loads(text):
                return EvalResult(**saved["result"]), True
        except (OSError, ValueError, TypeError):
            pass  # damaged: recompute below
    result = compute()
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            tmp.write_text(json.dumps({"key": json.loads(text), "result": dataclasses.asdict(result)}))
            os.replace(tmp, path)
        except OSError:
            pass  # a read-only cache: the run goes on without it
    return result, False
