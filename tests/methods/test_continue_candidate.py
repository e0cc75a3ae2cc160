"""``continue_candidate``: the final training starts from the selected search candidate's attacker."""

import json
import zipfile

import pytest

from arcs.commands import main

CONFIG = """
eval_episodes: 2
checkpoint_every: 100000
ppo: {n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 1, net_arch: [16], vec_env: dummy}
extra:
  rounds: 1
  candidates: 2
  search_steps: 256
  workers: 1
  finetune_steps: 128
  mask_updates: 1
  mask_min_updates: 1
  mask_refit_updates: 1
  mask_n_steps: 64
  warm_start_epochs: 1
  validation_episodes: 2
  validation_doses: false
  continue_candidate: CONTINUE
"""


def _run(tmp_path, method: str, cont: bool) -> tuple[dict, object]:
    cfg = tmp_path / f"{method}-{cont}.yaml"
    cfg.write_text(CONFIG.replace("CONTINUE", str(cont).lower()))
    out = tmp_path / f"{method}-{cont}"
    assert main(["attack", "--game", "sumo2d", "--method", method, "--steps", "128", "--seed", "3",
                 "--config", str(cfg), "--out", str(out)]) == 0
    return json.loads((out / "eval.json").read_text()), out


def _weights(path) -> bytes:
    with zipfile.ZipFile(path) as z:
        return z.read("policy.pth")


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ar", "arcs"])
def test_the_final_training_continues_the_selected_candidate(tmp_path, method):
    ev, out = _run(tmp_path, method, True)
    search = json.loads((out / "search" / "summary.json").read_text())
    sel = search["selected"]
    assert sel["attacker"].endswith("train/attacker.zip") and sel["attacker_steps"] == 256
    # every candidate kept its attacker; the budget counts all of their steps
    assert len(list((out / "search").glob("round_1/candidate_*/train/attacker.zip"))) == 2
    assert search["steps_trained"] == ev["search_steps_trained"] == 512
    cont = ev["continued_from"]
    assert cont["candidate"] == sel["label"] and cont["candidate_steps"] == 256
    assert cont["attacker_steps"] == 256 + ev["timesteps"]
    first = out / ("pre" if method == "arcs" else ".")
    # the final attacker trained on from the candidate's weights, so it is neither of them nor a fresh one
    assert _weights(first / "attacker.zip") != _weights(sel["attacker"])
    fresh, fresh_out = _run(tmp_path, method, False)
    assert "continued_from" not in fresh
    fresh_first = fresh_out / ("pre" if method == "arcs" else ".")
    assert _weights(fresh_first / "attacker.zip") != _weights(first / "attacker.zip")


def test_a_search_without_candidate_attackers_is_refused_by_name(tmp_path):
    from arcs.errors import ArcsError
    from arcs.methods.reward_selection import selected_attacker
    from arcs.methods.settings import SearchSettings
    from arcs.runs.folder import RunFolder

    folder = RunFolder.create(tmp_path / "run", {"game": "sumo2d"})
    (folder.path / "search").mkdir()
    folder.write("search/summary.json", {"selected": {"label": "round 1 candidate 0", "key": "r1c0"}})
    assert selected_attacker(folder, SearchSettings()) == (None, {})  # off by default
    with pytest.raises(ArcsError, match="left no attacker.*continue_candidate: false"):
        selected_attacker(folder, SearchSettings(continue_candidate=True))
