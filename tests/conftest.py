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
    """The tiny PPO of the tests: settings small enough to train in seconds, not minutes.

    A test that needs other settings derives them from this one with ``dataclasses.replace``
    (and says why), so that every test trains from the same base.
    """
    from arcs.config import PPOConfig

    return PPOConfig(n_steps=64, batch_size=64, n_envs=2, n_epochs=1, net_arch=[16])
