"""Fixtures of the MuJoCo tests: the shared reference folder (zoo files) when it exists."""

import os
from pathlib import Path

import pytest

if not os.environ.get("DISPLAY"):  # MuJoCo reads MUJOCO_GL once, when it is first imported
    os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco", reason="the MuJoCo games need the 'mujoco' extra")


def shared_dir() -> Path:
    env = os.environ.get("ARCS_SHARED_DIR")
    return Path(env) if env else Path(__file__).resolve().parents[3] / ".." / "shared"


@pytest.fixture(scope="session")
def zoo_dir() -> Path:
    """The original agent-zoo files (for tests only); skips when ../shared is absent."""
    d = shared_dir() / "zoo"
    if not (d / "SHA256SUMS").is_file():
        pytest.skip(f"no agent-zoo reference files at {d} (set ARCS_SHARED_DIR to the shared folder)")
    return d.resolve()


@pytest.fixture
def with_zoo(zoo_dir, monkeypatch) -> Path:
    monkeypatch.setenv("ARCS_ZOO_DIR", str(zoo_dir))
    return zoo_dir
