"""README stays short and true: its "Attack your own agent" block runs as written (issue 30)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def test_readme_is_short_with_no_long_bullet_or_cell():
    assert len(README.split()) <= 1500
    for line in README.splitlines():
        parts = line.split("|") if line.startswith("|") else [line] if line.lstrip().startswith("- ") else []
        for part in parts:
            assert len(part.split()) <= 60, part[:80]


def _own_agent_commands() -> list[str]:
    section = README.split("## Attack your own agent", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", section, flags=re.S)
    assert block is not None
    joined = block.group(1).replace("\\\n", " ")
    return [ln.split("#", 1)[0].strip() for ln in joined.splitlines() if ln.split("#", 1)[0].strip()]


@pytest.mark.slow
def test_the_own_agent_example_runs_as_written(tmp_path):
    pytest.importorskip("pettingzoo")
    commands = _own_agent_commands()
    assert len(commands) == 4 and all(c.startswith("arcs ") for c in commands)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    for line in commands:
        out = subprocess.run([sys.executable, "-m", "arcs", *shlex.split(line)[1:]], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=900)
        assert out.returncode == 0, f"{line}\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}"
    assert (tmp_path / "tag.gif").is_file()
