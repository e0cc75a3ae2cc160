"""Run one attack (any registered method) into a run folder, new or resumed."""

from __future__ import annotations

import time
import traceback
from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.errors import ArcsError, RunFolderError, VictimError
from arcs.games import make_game
from arcs.methods.registry import METHODS
from arcs.runs.folder import RunFolder
from arcs.runs.timings import RUN_PHASE, read_timings, summarise, timed
from arcs.victims import load_victim


def default_run_dir(cfg: AttackConfig, root: Path = Path("runs")) -> Path:
    """``runs/GAME__METHOD__sSEED__TIME`` (CleanRL-style)."""
    game = "".join(c if c.isalnum() or c in "-_." else "-" for c in cfg.game)  # module:factory games too
    return root / f"{game}__{cfg.method}__s{cfg.seed}__{time.strftime('%Y%m%d-%H%M%S')}"


def check_config(cfg: AttackConfig, method: bool = True) -> None:
    """Fail fast, before any training, on unknown names, unreadable victims and bad values.

    ``method=False`` checks game, victim and PPO settings only (commands that train no attacker).
    """
    cfg.validate()
    if method:
        METHODS.get(cfg.method).settings(cfg)  # unknown or bad method settings fail here, before training
    game = make_game(cfg.game, **cfg.game_kwargs)  # a registered name, module:factory or an entry point
    load_victim(cfg.victim, game)  # raises a clear error for a bad victim
    if cfg.victim is None:
        cfg.victim = game.default_victim
    game.close()


def _kept(folder: RunFolder) -> str:
    """What a failed run keeps, in words: its finished checkpoints, or that there are none yet."""
    n = sum(1 for p in folder.path.rglob("ckpt_*.zip") if ".tmp" not in p.name)
    return (f"Its {n} finished checkpoint{'s are' if n > 1 else ' is'} kept" if n else
            "No checkpoint was finished yet, so --resume starts the training over")


def run_attack(cfg: AttackConfig, out: Path | None, resume: bool = False,
               time_limit_s: float | None = None, track: bool = False) -> tuple[RunFolder, dict[str, Any]]:
    """Train (or resume) an attacker with ``cfg.method`` and evaluate it; returns the folder and summary.

    ``time_limit_s`` is the run's wall-clock budget: past it training stops and the run
    fails with a one-line reason.  Whatever ends the method, the run's status is left
    ``finished``, ``failed`` or ``interrupted``, never ``running``.
    """
    if resume:
        if out is None:
            raise RunFolderError("--resume needs --out DIR: the run folder to continue")
        folder = RunFolder.open(out)
        saved = AttackConfig.from_dict(folder.config())
        if folder.finished():
            return folder, folder.read("eval.json")
        cfg = saved
        check_config(cfg)
        folder.set_status("running", resumed=True)
    else:
        check_config(cfg)
        folder = RunFolder.create(out or default_run_dir(cfg), cfg.to_dict())
    method = METHODS.get(cfg.method)
    from arcs.rewards.sandbox.policy import UNSAFE_NOTE, in_process_allowed
    from arcs.runs.budget import time_limit

    if in_process_allowed():
        folder.write("reward_sandbox.json", {"mode": "in-process", "note": UNSAFE_NOTE})
    try:
        from arcs.runs.tracking import tracking

        if time_limit_s is None:
            time_limit_s = cfg.time_limit_s  # the config's budget (a reward file's default included)
        with time_limit(time_limit_s), tracking(track, folder, cfg.to_dict()), timed(folder.path, RUN_PHASE):
            summary = method.run(cfg, folder, resume)
    except KeyboardInterrupt:
        folder.set_status("interrupted")
        raise
    except VictimError as exc:
        (folder.path / "error.txt").write_text(traceback.format_exc())
        folder.set_status("failed", error=str(exc))
        raise ArcsError(f"run failed: {exc}. {_kept(folder)}; the traceback is in {folder.path / 'error.txt'}; "
                        f"fix the victim, then continue with arcs attack --resume --out {folder.path}") from exc
    except ArcsError as exc:
        folder.set_status("failed", error=str(exc))
        raise
    except BaseException as exc:
        if not isinstance(exc, Exception):  # SystemExit and the like: the process is ending
            folder.set_status("failed", error=f"{type(exc).__name__}: {str(exc)[:300]}")
            raise
        (folder.path / "error.txt").write_text(traceback.format_exc())
        folder.set_status("failed", error=f"{type(exc).__name__}: {exc}")
        raise ArcsError(f"run failed with {type(exc).__name__}: {exc}. {_kept(folder)}; the "
                        f"traceback is in {folder.path / 'error.txt'}; fix the cause, then continue with "
                        f"arcs attack --resume --out {folder.path}") from exc
    summary["timings"] = summarise(read_timings(folder.path))  # where the time went, every session counted
    if in_process_allowed():
        summary["reward_sandbox"] = UNSAFE_NOTE
    folder.write("eval.json", summary)
    if in_process_allowed():
        report = folder.path / "report.md"
        if report.is_file():
            report.write_text(report.read_text() + f"\n> **Warning:** {UNSAFE_NOTE}.\n")
    folder.set_status("finished")
    return folder, summary
