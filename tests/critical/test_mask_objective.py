"""The mask's objective: make the victim fail (the paper's) or make it win ("rescue")."""

from dataclasses import replace

import numpy as np
import pytest

from arcs.commands import main
from arcs.config import AttackConfig
from arcs.critical import DualState, train_mask
from arcs.critical.mask import MaskEnv
from arcs.critical.settings import MaskSettings
from arcs.errors import ArcsError
from arcs.methods.cs.phases import _load_mask, _save_mask
from arcs.methods.cs.settings import CSSettings
from arcs.reports.critical_report import mask_lines
from arcs.train.attacker_env import EnvSpec

# The zero runner never reaches the goal: every episode is the victim's failure, whatever the mask does.
ALWAYS_FAILS = EnvSpec("pass2d", victim="zero")


def _zero_attacker(obs):
    return np.zeros(2, dtype=np.float32)


def _episode_return(objective: str) -> float:
    env = MaskEnv(ALWAYS_FAILS, _zero_attacker, seed=0, objective=objective)
    env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        _, r, done, _, info = env.step(1)  # never perturb: no step cost either
        total += r
    assert info["outcome"] == "attacker_win"
    return total


def test_the_mask_is_paid_for_the_victim_failing_or_for_it_winning():
    assert _episode_return("failure") == 1.0  # the victim's outcome is -1: the paper's mask gains it
    assert _episode_return("rescue") == -1.0


@pytest.fixture
def mask_ppo(tiny_ppo):
    return replace(tiny_ppo, n_steps=240, batch_size=240, n_epochs=1)


def test_a_rescue_mask_counts_the_victim_not_failing_towards_its_stopping_rule(mask_ppo):
    # where the victim always fails the paper's mask saturates at once (tests/critical/test_critical.py);
    # for a rescue mask the same episodes are the worst it can do, so it never saturates
    s = MaskSettings(n_steps=240, updates=4, min_updates=3, window=2, objective="failure")
    assert train_mask(ALWAYS_FAILS, _zero_attacker, DualState(c1=10, c2=5), mask_ppo, s).stopped == "saturated"
    res = train_mask(ALWAYS_FAILS, _zero_attacker, DualState(c1=10, c2=5), mask_ppo, replace(s, objective="rescue"))
    assert res.stopped != "saturated" and res.updates == 4
    assert res.objective == "rescue" and res.summary()["objective"] == "rescue"


def test_a_saved_mask_keeps_its_objective(mask_ppo, tmp_path):
    s = MaskSettings(n_steps=240, objective="rescue")
    res = train_mask(ALWAYS_FAILS, _zero_attacker, DualState(c1=10, c2=5), mask_ppo, s, updates=1)
    _save_mask(res, tmp_path, "mask")
    assert _load_mask(tmp_path, "mask").objective == "rescue"


def test_the_report_names_a_rescue_objective_and_not_the_paper_one():
    base = {"c1": 10, "c2": 5, "d1": 5.0, "d2": 5.0, "nu1": 0.0, "nu2": 0.0, "normalised": True, "nu_max": 1.0,
            "updates": 3, "stopped": "budget", "final_mean_n": 7.0, "final_failure_rate": 0.5}
    assert "Objective: rescue" in mask_lines({**base, "objective": "rescue"})[0]
    assert "Objective" not in mask_lines({**base, "objective": "failure"})[0]
    assert "Objective" not in mask_lines(base)[0]  # a summary written before the setting existed


def test_an_unknown_objective_is_refused_everywhere_it_can_be_set(tmp_path, capsys):
    with pytest.raises(ArcsError, match="mask objective must be one of failure, rescue"):
        MaskSettings(objective="harm").validate()
    with pytest.raises(ArcsError, match="mask objective"):
        CSSettings(mask_objective="harm").resolve(AttackConfig(steps=1000))
    assert CSSettings(mask_objective="rescue").resolve(AttackConfig(steps=1000)).mask().objective == "rescue"
    assert main(["critical", "--game", "pass2d", "--objective", "harm", "--updates", "1",
                 "--out", str(tmp_path / "c")]) == 2
    assert "mask objective must be one of failure, rescue" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
