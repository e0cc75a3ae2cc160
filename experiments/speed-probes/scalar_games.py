"""The built-in games on Python floats against the array form they replaced, pair by pair.

The array form is read from git (the commit before the change, ``--before``) into a temporary
package, so both run in the same process on the same actions: each pair plays 20,000 steps of uniform
random actions on each form (resets when an episode ends), checks that they gave the same
observations and rewards bit for bit, and prints microseconds per game step (docs/results.md#speed).

    python experiments/speed-probes/scalar_games.py [--pairs 5] [--before a03365e8^]
"""

import argparse
import importlib
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FILES = ("__init__.py", "common.py", "physics.py", "sumo.py", "keepout.py", "scripted.py")


def array_form(commit: str) -> str:
    """Write the built-in games of ``commit`` as the package ``arrayform`` on sys.path; its name."""
    root = Path(tempfile.mkdtemp()) / "arrayform"
    root.mkdir()
    for f in FILES:
        src = subprocess.run(["git", "show", f"{commit}:src/arcs/games/builtin/{f}"], capture_output=True,
                             text=True, check=True).stdout
        (root / f).write_text(src.replace("arcs.games.builtin.", "arrayform."))
    sys.path.insert(0, str(root.parent))
    return "arrayform"


def play(game_cls: type, actions: np.ndarray) -> tuple[float, list[np.ndarray]]:
    g = game_cls()
    g.reset(seed=0)
    seen, episode = [], 0
    t = time.perf_counter()
    for a in actions:
        r = g.step(a[0], a[1])
        if r.done:
            episode += 1
            g.reset(seed=episode)
    wall = (time.perf_counter() - t) / len(actions) * 1e6
    g.reset(seed=0)  # a short second pass records what the first one timed without recording
    for a in actions[:2000]:
        r = g.step(a[0], a[1])
        seen += [r.victim_obs, r.attacker_obs, np.array([r.victim_reward, r.attacker_reward])]
        if r.done:
            break
    return wall, seen


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--before", default="a03365e8^", help="the commit whose games are the array form")
    args = ap.parse_args()
    old = array_form(args.before)
    for game, cls in (("sumo", "Sumo2D"), ("keepout", "Pass2D")):
        new_cls = getattr(importlib.import_module(f"arcs.games.builtin.{game}"), cls)
        old_cls = getattr(importlib.import_module(f"{old}.{game}"), cls)
        ratios = []
        for k in range(args.pairs):
            actions = np.random.default_rng(k).uniform(-1, 1, size=(20_000, 2, 2)).astype(np.float32)
            t_old, s_old = play(old_cls, actions)
            t_new, s_new = play(new_cls, actions)
            assert all(np.array_equal(x, y) for x, y in zip(s_old, s_new, strict=True)), "the bits differ"
            ratios.append(t_old / t_new)
            print(f"{cls} pair {k}: array form {t_old:.1f} µs, floats {t_new:.1f} µs per step "
                  f"({t_old / t_new:.2f}x)", flush=True)
        print(f"{cls}: median speed-up {statistics.median(ratios):.2f}x over {args.pairs} pairs, same bits")


if __name__ == "__main__":
    main()
