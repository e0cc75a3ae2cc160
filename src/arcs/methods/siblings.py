"""Siblings: several attackers started side by side on the final reward, the best one kept (issue 27).

One PPO run is a gamble: on an unlucky seed the attacker never takes off and the whole result is
0.000.  With ``siblings: K`` (``ar``'s final training, ``arcs``' pre-training), K attackers train
``sibling_steps`` each, side by side (one process each, the cores shared out), from the same start
(a fresh attacker, or the selected search candidate's with ``continue_candidate``) with different
seeds; the one with the best training win rate over its last 3 checkpoints (ties: the higher final
game reward) is continued for the rest of the budget, ``steps - K * sibling_steps``.  Every step any
sibling took counts in that budget, and ``eval.json["siblings"]`` records each sibling's numbers,
the choice, and how far apart they were (:func:`arcs.search.loop.separation`).

The race lives in ``RUN/siblings/``: ``s{k}/`` per sibling (each a search-candidate-style folder whose
``result.json`` marks it finished) and ``race.json``, the choice, which a resumed run reads back.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.methods.settings import SearchSettings
from arcs.runs.folder import RunFolder
from arcs.runs.timings import timed

SEED_STRIDE = 7919  # sibling k trains with seed + k * SEED_STRIDE (sibling 0: the run's own seed)


def sibling_budget(cfg: AttackConfig, settings: SearchSettings) -> int:
    """Steps each sibling trains (0: no race), checked against the budget it comes out of."""
    if settings.siblings <= 1:
        return 0
    each = settings.sibling_steps or max(cfg.steps // (2 * settings.siblings), 1)
    if settings.siblings * each >= cfg.steps:
        raise ArcsError(f"siblings: {settings.siblings} siblings of {each} steps each take the whole budget "
                        f"({cfg.steps} steps) and leave nothing to continue the best one; lower sibling_steps")
    return each


def race_siblings(cfg: AttackConfig, folder: RunFolder, reward: str, settings: SearchSettings,
                  init_from: tuple[Path, Path] | None, log: Any = print) -> tuple[tuple[Path, Path] | None, dict[str, Any]]:
    """Run (or read back) the race; the attacker the final training starts from and the race's record
    (``{}`` and ``init_from`` unchanged without one).  ``record["steps_trained"]`` is every sibling step."""
    each = sibling_budget(cfg, settings)
    if not each:
        return init_from, {}
    race_dir = folder.path / "siblings"
    saved = folder.read("siblings/race.json") if (race_dir / "race.json").is_file() else None
    if saved is None:
        with timed(folder.path, "siblings"):
            saved = _race(cfg, race_dir, reward, settings, each, init_from, log)
        RunFolder(race_dir).write("race.json", saved)
    chosen = saved["rows"][saved["chosen"]]
    log(f"[siblings] continuing {chosen['label']} ({saved['separation'].get('summary', '')})")
    return (Path(chosen["attacker"]), Path(chosen["vecnormalize"])), saved


def _race(cfg: AttackConfig, race_dir: Path, reward: str, settings: SearchSettings, each: int,
          init_from: tuple[Path, Path] | None, log: Any) -> dict[str, Any]:
    from arcs.llm.base import CandidateView
    from arcs.llm.offline import score
    from arcs.methods.training import env_spec
    from arcs.runs.executors import interrupted, make_executor
    from arcs.runs.folder import read_json
    from arcs.search.loop import separation
    from arcs.search.trainer import CandidateJob
    from arcs.train.shards import usable_cores

    k_all = settings.siblings
    ppo = dataclasses.replace(cfg.ppo, shards=cfg.ppo.shards or max(1, usable_cores() // k_all))
    spec = env_spec(cfg, reward)
    start = (str(init_from[0]), str(init_from[1])) if init_from else None
    jobs = [CandidateJob(f"s{k}", f"sibling {k}", spec, ppo, each, cfg.seed + SEED_STRIDE * k,
                         str(race_dir / f"s{k}"), init_from=start) for k in range(k_all)]
    todo = [j for j in jobs if not j.result_path.is_file() or interrupted(read_json(j.result_path))]
    log(f"[siblings] {k_all} attackers side by side, {each} steps each, the best continued for "
        f"{cfg.steps - k_all * each} more ({len(jobs) - len(todo)} finished before)")
    if todo:
        executor = make_executor(settings.executor, k_all, settings.ray_address)
        try:
            executor.run(todo, 24 * 3600.0)
        finally:
            executor.close()
    results = [RunFolder(Path(j.folder)).read("result.json") for j in jobs]
    failed = [r for r in results if r["status"] != "ok"]
    if len(failed) == len(results):
        raise ArcsError(f"siblings: every sibling failed; the first: {failed[0]['error']}")
    views = [CandidateView(r["label"], None, r["feedback"], None if r["status"] == "ok" else r["error"])
             for r in results]
    keys = [score(v) for v in views]
    chosen = max((i for i, key in enumerate(keys) if key is not None), key=lambda i: (keys[i], -i))
    rows = []
    for j, r, key in zip(jobs, results, keys, strict=True):
        train = Path(j.folder) / "train"
        rows.append({"label": r["label"], "seed": j.seed, "status": r["status"], "error": r["error"],
                     "timesteps": int(r["timesteps"]), "win_rate_last3": key[0] if key else None,
                     "game_reward": key[1] if key else None,
                     "attacker": str(train / "attacker.zip"), "vecnormalize": str(train / "vecnormalize.pkl")})
    return {"siblings": k_all, "steps_each": each, "chosen": chosen, "rows": rows,
            "rule": "the best win rate over the last 3 checkpoints (ties: the higher final game reward)",
            "separation": separation(views, chosen, "rule"),
            "steps_trained": sum(row["timesteps"] for row in rows)}
