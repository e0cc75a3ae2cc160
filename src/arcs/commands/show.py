"""``arcs show``: print a run folder's resolved config, status and results."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``show`` subcommand to the ``arcs`` parser."""
    sh = sub.add_parser("show", help="print a run folder's resolved config, status and results")
    sh.add_argument("run", type=Path, help="a run folder")
    return sh


def cmd_show(args: argparse.Namespace) -> int:
    """Print the run's state, its config as YAML and each evaluated attacker's success interval."""
    import yaml

    from arcs.runs.attacker_files import training_folder
    from arcs.runs.folder import RunFolder

    folder = RunFolder.open(training_folder(args.run))
    print(f"# {folder.path}: {folder.status().get('state', '?')}")
    print(yaml.safe_dump(folder.config(), sort_keys=False, default_flow_style=None).rstrip())
    settings = resolved_method_settings(folder.config())
    if settings:
        print(f"# settings of method {folder.config().get('method')}, resolved (its defaults, then extra):")
        print(yaml.safe_dump({"method_settings": settings}, sort_keys=False, default_flow_style=None).rstrip())
    ev = folder.path / "eval.json"
    if ev.is_file():
        results = json.loads(ev.read_text()).get("results", {})
        for name, res in results.items() if isinstance(results, dict) else ():
            rate = res.get("success_rate", {}) if isinstance(res, dict) else {}
            if isinstance(rate, dict) and {"value", "low", "high"} <= set(rate):
                print(f"# {name}: success {rate['value']:.3f} [{rate['low']:.3f}, {rate['high']:.3f}]")
    return 0


def resolved_method_settings(raw: dict[str, Any]) -> dict[str, Any]:
    """The run's method settings as the method ran them (typed defaults, ``extra``, budgets derived from
    ``steps``); empty for a method without settings, or a folder whose config is not a run's."""
    from arcs.config import AttackConfig
    from arcs.errors import ArcsError
    from arcs.methods import METHODS

    method = raw.get("method")
    if not isinstance(method, str) or method not in METHODS:
        return {}
    try:
        cfg = AttackConfig.from_dict({k: v for k, v in raw.items() if k not in ("phase", "candidate", "command")})
        return dict(METHODS.entry(method).load().settings(cfg).to_dict())
    except (ArcsError, TypeError, ValueError):
        return {}


HANDLERS = {"show": cmd_show}
