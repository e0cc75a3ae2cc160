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
