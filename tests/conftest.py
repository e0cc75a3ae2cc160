import os

import pytest
import torch

os.environ.setdefault("MPLBACKEND", "Agg")
if "ARCS_CACHE_DIR" not in os.environ:  # reference results cached per test session, never in ~/.cache
    import tempfile

    os.environ["ARCS_CACHE_DIR"] = tempfile.mkdtemp(prefix="arcs-test-cache-")
torch.set_num_threads(1)


@pytest.fixture
def tiny_ppo():
    """PPO settings small enough for tests (seconds, not minutes)."""
    from arcs.config import PPOConfig

    return PPOConfig(n_steps=64, batch_size=64, n_envs=2, n_epochs=1, net_arch=[16])
