"""``siblings``: attackers started side by side on the final reward, the best continued, every step counted."""

import json

import pytest

from arcs.commands import main
from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.methods.settings import SearchSettings
from arcs.methods.siblings import SEED_STRIDE, sibling_budget

CONFIG = """
eval_episodes: 2
checkpoint_every: 100000
ppo: {n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 1, net_arch: [16], vec_env: dummy}
extra:
  rounds: 1
  candidates: 1
  search_steps: 128
  workers: 1
  siblings: 2
  sibling_steps: 128
  finetune_steps: 128
  mask_updates: 1
  mask_min_updates: 1
  mask_refit_updates: 1
  mask_n_steps: 64
  warm_start_epochs: 1
  validation_episodes: 2
  validation_doses: false
"""


def _run(tmp_path, method: str, steps: int, *extra: str) -> tuple[dict, object]:
    cfg = tmp_path / "siblings.yaml"
    cfg.write_text(CONFIG)
    out = tmp_path / method
    assert main(["attack", "--game", "sumo2d", "--method", method, "--steps", str(steps), "--seed", "3",
                 "--config", str(cfg), "--out", str(out), *extra]) == 0
    return json.loads((out / "eval.json").read_text()), out


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ar", "arcs"])
def test_the_best_sibling_is_continued_and_every_step_counts(tmp_path, method):
    steps = 512
    ev, out = _run(tmp_path, method, steps)
    race = ev["siblings"]
    assert race == json.loads((out / "siblings" / "race.json").read_text())
    assert [row["seed"] for row in race["rows"]] == [3, 3 + SEED_STRIDE]
    assert all(row["status"] == "ok" and row["timesteps"] == 128 for row in race["rows"])
    assert race["steps_trained"] == 256 and race["separation"]["decided_by"] == "rule"
    keys = [(row["win_rate_last3"], row["game_reward"]) for row in race["rows"]]
    assert race["chosen"] == max(range(2), key=lambda i: (keys[i], -i))
    chosen = race["rows"][race["chosen"]]
    first = out / ("pre" if method == "arcs" else ".")
    trained = json.loads((first / "metrics.jsonl").read_text().splitlines()[-1])["timesteps"]
    assert trained == steps - 256  # the rest of the budget, from the chosen sibling
    if method == "ar":
        assert ev["timesteps"] == steps
        assert ev["continued_from"] == {"sibling": chosen["label"], "attacker_steps": 128 + trained}
    else:
        assert ev["pretrain_steps"] == steps and ev["timesteps"] == steps + 128
        assert ev["labels"]["pre"] == f"AR ({steps} steps)"
        assert ev["continued_from"]["attacker_steps"] == 128 + trained + 128
    # a resumed run reads the race back instead of training the siblings again
    stamp = (out / "siblings" / "s0" / "result.json").stat().st_mtime_ns
    (out / "eval.json").unlink()
    assert main(["attack", "--resume", "--out", str(out)]) == 0
    assert (out / "siblings" / "s0" / "result.json").stat().st_mtime_ns == stamp
    assert json.loads((out / "eval.json").read_text())["siblings"] == race


def test_the_race_must_leave_steps_to_continue():
    cfg = AttackConfig(game="sumo2d", method="ar", steps=512)
    assert sibling_budget(cfg, SearchSettings()) == 0
    assert sibling_budget(cfg, SearchSettings(siblings=2)) == 128
    with pytest.raises(ArcsError, match="take the whole budget"):
        sibling_budget(cfg, SearchSettings(siblings=2, sibling_steps=256))
