"""Every command block of docs/guide.md marked ``<!-- tested -->`` runs as written."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]  # the repository root
GUIDE = ROOT / "docs" / "guide.md"
BLOCKS = re.findall(r"<!-- tested -->\s*```bash\n(.*?)```", GUIDE.read_text(), flags=re.S)


def test_the_guide_has_tested_blocks():
    assert len(BLOCKS) >= 3


@pytest.mark.slow
@pytest.mark.parametrize("block", BLOCKS, ids=[b.split("\n")[0][:60] for b in BLOCKS])
def test_guide_block_runs(block, tmp_path):
    pytest.importorskip("pettingzoo")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    for line in filter(None, (ln.strip() for ln in block.splitlines())):
        args = shlex.split(line)
        assert args[0] == "arcs", line
        out = subprocess.run([sys.executable, "-m", "arcs", *args[1:]], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, f"{line}\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}"


UNTESTED = [b for b in re.findall(r"```bash\n(.*?)```", GUIDE.read_text(), flags=re.S) if b not in BLOCKS]


def test_every_command_of_the_guide_parses_and_names_what_exists():
    """The long-running blocks (not run here): each ``arcs`` line parses against the CLI, and the
    experiments, variants and files it names exist; every other line is a known tool's."""
    import yaml

    from arcs.commands import build_parser

    lines = [ln.strip() for b in UNTESTED for ln in b.splitlines() if ln.strip()]
    assert lines, "the guide's untested blocks hold commands"
    for line in lines:
        args = shlex.split(line)
        if args[0] == "ray":
            assert args[1] == "up" and yaml.safe_load((ROOT / args[2]).read_text()), line
            continue
        assert args[0] == "arcs", line
        ns = build_parser().parse_args(args[1:])
        if ns.command == "experiment" and ns.action == "run":
            data = yaml.safe_load((ROOT / "configs" / "experiments" / f"{ns.name}.yaml").read_text())
            assert ns.variant in data["variants"], line
