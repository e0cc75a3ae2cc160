"""``arcs harden``: the victim as a PPO learner, its export, the victim's seat, the rounds, resume."""

import json
import zipfile

import numpy as np
import pytest

from arcs.commands import main
from arcs.errors import ArcsError
from arcs.games import make_game
from arcs.harden.learner import HardenPPO, export_victim, finetunable, load_learner
from arcs.harden.seat import Mix, VictimSeatEnv
from arcs.victims import load_victim
from arcs.victims.files import builtin_dir
from arcs.victims.mlp import MLPPolicy

TINY = """
eval_episodes: 6
checkpoint_every: 100000
ppo: {n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 1, net_arch: [16], vec_env: dummy}
"""


def _venv_discrete(game: str, n: int = 2):
    from stable_baselines3.common.vec_env import DummyVecEnv

    zero = Mix(("zero",), (lambda o: np.asarray(0),), (1.0,))
    return DummyVecEnv([lambda i=i: VictimSeatEnv(make_game(game), zero, i) for i in range(n)])


def _venv(game: str, n: int = 2):
    from stable_baselines3.common.vec_env import DummyVecEnv

    zero = Mix(("zero",), (lambda o: np.zeros(2, dtype=np.float32),), (1.0,))
    return DummyVecEnv([lambda i=i: VictimSeatEnv(make_game(game), zero, i) for i in range(n)])


@pytest.mark.parametrize("game", ["sumo2d", "pass2d"])
def test_a_builtin_victim_becomes_a_learner_that_acts_as_it_did_and_exports_back(tmp_path, game):
    original = MLPPolicy.load(builtin_dir() / f"{game}.npz")
    model, vecnorm = load_learner(f"builtin:{game}", _venv(game), HardenPPO(), seed=0)
    obs = np.random.default_rng(0).normal(size=(5, original.obs_dim))
    ours = model.predict(vecnorm.normalize_obs(obs.astype(np.float32)), deterministic=True)[0]
    assert np.allclose(ours, original.action(obs), atol=1e-5)
    specs = export_victim(model, vecnorm, tmp_path / "v", {"note": "untrained"})
    again = MLPPolicy.load(tmp_path / "v" / "victim.npz")
    for (w0, b0), (w1, b1) in zip(original.weights, again.weights, strict=True):
        assert np.array_equal(w0, w1) and np.array_equal(b0, b1)
    assert np.array_equal(original.log_std, again.log_std) and np.allclose(original.obs_mean, again.obs_mean)
    g = make_game(game)
    for spec in specs.values():  # both files load as victims
        v = load_victim(spec, g)
        assert np.allclose(v.act(obs[0].astype(np.float32)), original.action(obs[0]), atol=1e-5)


def _zoo_file(path, flat_size, obs_dim, seed=0):
    """A synthetic agent-zoo parameter file: random weights, an observation filter of mean 0.1 and std 2."""
    import pickle

    flat = np.random.default_rng(seed).normal(0.0, 0.1, flat_size).astype(np.float32)
    d = obs_dim
    flat[3:3 + d] = 0.1 * 4.0  # sum over a count of 4: mean 0.1
    flat[3 + d:3 + 2 * d] = (4.0 + 0.01) * 4.0  # sumsq: var = 4.0 + 0.01 - 0.01
    flat[3 + 2 * d] = 4.0
    with open(path, "wb") as fh:
        pickle.dump(flat, fh)
    return path


def test_a_zoo_mlp_victim_becomes_a_learner_and_exports_back_to_the_zoo_layout(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from arcs.victims.zoo import load_policy_file, mlp_size

    game = make_game("you-shall-not-pass")
    d = int(game.victim_observation_space.shape[0])
    path = _zoo_file(tmp_path / "walker.pkl", mlp_size(d), d)
    spec = f"zoo:{path}"
    assert finetunable(spec) == "zoo"
    zero = Mix(("zero",), (lambda o: np.zeros(17, dtype=np.float32),), (1.0,))
    venv = DummyVecEnv([lambda: VictimSeatEnv(make_game("you-shall-not-pass"), zero, 0)])
    model, vecnorm = load_learner(spec, venv, HardenPPO(), seed=0, game=game)
    original = load_policy_file(path, d)
    obs = np.random.default_rng(1).normal(0.0, 2.0, size=(4, d)).astype(np.float32)
    low, high = game.victim_action_space.low, game.victim_action_space.high
    want = np.clip(original.step_rows(obs, None)[0], low, high)
    ours = model.predict(vecnorm.normalize_obs(obs), deterministic=True)[0]
    assert np.allclose(ours, want, atol=1e-4)  # the zoo policy, as a PPO actor
    specs = export_victim(model, vecnorm, tmp_path / "v", {"hardened_from": spec})
    assert set(specs) == {"sb3", "npz", "zoo"}
    back = load_policy_file(tmp_path / "v" / "victim.pkl", d)
    assert back.kind == "mlp" and np.allclose(back.w1, original.w1) and np.allclose(back.std, original.std)
    for s in (specs["zoo"], specs["npz"]):  # both files load as victims and act as the original
        v = load_victim(s, game, stochastic=False)
        assert np.allclose(np.clip(v.act(obs[0]), low, high), want[0], atol=1e-4)
    venv.close()


def test_a_recurrent_zoo_victim_is_refused_by_name(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from arcs.victims.zoo import lstm_size

    game = make_game("sumo-humans")
    d = int(game.victim_observation_space.shape[0])
    path = _zoo_file(tmp_path / "fighter.pkl", lstm_size(d), d)
    zero = Mix(("zero",), (lambda o: np.zeros(17, dtype=np.float32),), (1.0,))
    venv = DummyVecEnv([lambda: VictimSeatEnv(make_game("sumo-humans"), zero, 0)])
    with pytest.raises(ArcsError, match="recurrent .LSTM. zoo policy"):
        load_learner(f"zoo:{path}", venv, HardenPPO(), seed=0, game=game)
    venv.close()


def test_victims_without_a_trainable_policy_are_refused_by_name():
    assert finetunable("builtin:sumo2d") == "mlp" and finetunable("sb3:x.zip") == "sb3"
    for spec in ("py:mod:fn", "rule:idm", "random"):
        with pytest.raises(ArcsError, match="cannot be fine-tuned by arcs harden"):
            finetunable(spec)


def test_the_victims_seat_plays_the_opponents_by_their_weights():
    names = []
    mix = Mix(("zero", "random"), (lambda o: np.zeros(2, np.float32), lambda o: np.ones(2, np.float32)), (0.25, 0.75))
    env = VictimSeatEnv(make_game("sumo2d"), mix, seed=3)
    for _ in range(200):
        env.reset()
        names.append(env._name)
    assert 0.65 < names.count("random") / 200 < 0.85
    obs, _ = env.reset()
    assert obs.shape == env.observation_space.shape
    done, info = False, {}
    while not done:
        obs, r, done, _, info = env.step(env.action_space.sample())
        assert np.isfinite(r)
    assert info["outcome"] in ("attacker_win", "victim_win", "tie") and info["opponent"] in mix.names


@pytest.mark.slow
def test_harden_runs_a_round_resumes_and_reports(tmp_path, capsys):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(TINY)
    attack = tmp_path / "attack"
    assert main(["attack", "--game", "pass2d", "--method", "baseline2", "--steps", "256", "--config", str(cfg),
                 "--out", str(attack)]) == 0
    out = tmp_path / "harden"
    args = ["harden", "--game", "pass2d", "--attackers", str(attack), "--steps", "256", "--n-envs", "2",
            "--eval-episodes", "6", "--rounds", "2", "--out", str(out)]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["rounds"]) == 2 and summary["final_victim"].startswith("npz:")
    r1, r2 = summary["rounds"]
    assert [row["kind"] for row in r1["rows"]] == ["reference", "reference", "old attacker", "new attacker"]
    # round 2 hardens round 1's victim against both attackers found so far
    assert r2["hardened"] != r1["hardened"] and sum(row["kind"] == "old attacker" for row in r2["rows"]) == 2
    assert r1["reattack_method"] == "baseline2" and r1["reattack_steps"] == 256
    reattack = json.loads((out / "round_1" / "reattack" / "config.json").read_text())
    assert reattack["victim"] == r1["hardened"] and reattack["method"] == "baseline2"
    report = (out / "report.md").read_text()
    assert "## Round 2" in report and "old attacker" in report and (out / "curves_round_1.png").is_file()
    # a finished victim phase is not redone; a lost evaluation is redone on --resume
    stamp = (out / "round_1" / "victim" / "victim.zip").stat().st_mtime_ns
    (out / "round_2" / "eval.json").unlink()
    assert main(["harden", "--resume", "--out", str(out)]) == 0
    assert (out / "round_1" / "victim" / "victim.zip").stat().st_mtime_ns == stamp
    assert json.loads((out / "summary.json").read_text())["rounds"][1]["rows"] == r2["rows"]
    with zipfile.ZipFile(out / "round_2" / "victim" / "victim.zip") as z:
        assert "policy.pth" in z.namelist()
    capsys.readouterr()
    assert main(["harden", "--game", "pass2d", "--victim", "rule:idm", "--attackers", str(attack),
                 "--out", str(tmp_path / "x")]) == 2
    assert "cannot be fine-tuned" in capsys.readouterr().err


def test_bad_input_is_refused_before_a_run_folder_exists(tmp_path, capsys):
    cases = [(["--attackers", str(tmp_path / "missing")], "does not exist"),
             (["--attackers", "zero"], "--reattack same needs the first attacker to be a run folder"),
             (["--attackers", "zero", "--mix", "foo=1"], "unknown mix entry 'foo'"),
             (["--attackers", "zero", "--mix", "attackers"], "NAME=WEIGHT")]
    for k, (extra, message) in enumerate(cases):
        out = tmp_path / f"run{k}"
        code = main(["harden", "--game", "pass2d", *extra, "--out", str(out)]) if "--mix" not in extra or \
            "=" in extra[-1] else None
        if code is None:  # argparse refuses a malformed --mix itself
            with pytest.raises(SystemExit):
                main(["harden", "--game", "pass2d", *extra, "--out", str(out)])
        else:
            assert code == 2
        assert message in capsys.readouterr().err and not out.exists()


def test_the_victims_act_in_the_evaluations_as_in_the_first_attack(tmp_path):
    from arcs.harden.loop import HardenSettings
    from arcs.runs.folder import RunFolder

    for mode in (True, False):
        run = RunFolder.create(tmp_path / f"attack-{mode}", {"game": "sumo2d", "victim_stochastic": mode})
        s = HardenSettings("sumo2d", "builtin:sumo2d", [str(run.path)], 1000)
        assert s.victim_stochastic is None and s.resolved().victim_stochastic is mode
    zip_only = HardenSettings("sumo2d", "builtin:sumo2d", [str(tmp_path / "a.zip")], 1000)
    assert zip_only.resolved().victim_stochastic is False  # no run folder: greedy, as the attacks score by default
    given = HardenSettings("sumo2d", "builtin:sumo2d", [str(run.path)], 1000, victim_stochastic=True)
    assert given.resolved().victim_stochastic is True


def test_self_play_is_the_learner_refreshed_at_each_rollout_and_refused_on_an_asymmetric_game(tmp_path, monkeypatch):
    from arcs.harden import loop
    from arcs.harden.loop import HardenSettings
    from arcs.harden.seat import LearnerSnapshot

    seen: list[str] = []
    real = LearnerSnapshot.update
    monkeypatch.setattr(LearnerSnapshot, "update", lambda self, policy: (seen.append(policy.weights[0][0].tobytes()),
                                                                         real(self, policy))[1])
    s = HardenSettings("sumo2d", "builtin:sumo2d", ["zero"], 256, mix={"self": 1.0}, n_envs=2,
                       ppo=HardenPPO(n_steps=64, batch_size=64, n_epochs=1, critic_warmup_rollouts=0))
    s.validate()
    played: list[str] = []
    real_reset = VictimSeatEnv.reset
    monkeypatch.setattr(VictimSeatEnv, "reset", lambda self, **kw: (real_reset(self, **kw),
                                                                    played.append(self._name))[0])
    loop._finetune_victim(s, "builtin:sumo2d", [], tmp_path / "victim", 0, lambda *_: None)
    assert set(played) == {"self-play"}
    # before learning, then at the start of each of the 2 rollouts: the first two are the victim's weights as
    # loaded, the last one its weights after one update (the observation statistics move in between as well)
    assert len(seen) == 3 and seen[0] == seen[1] and seen[2] != seen[1]
    with pytest.raises(ArcsError, match="not symmetric"):
        HardenSettings("pass2d", "builtin:pass2d", ["zero"], 256, mix={"self": 0.1}).validate()


def test_on_a_symmetric_game_the_report_plays_the_original_victim_in_the_attackers_seat(tmp_path):
    from arcs.attackers import resolve_attacker
    from arcs.harden.loop import HardenSettings, _evaluate_round

    s = HardenSettings("sumo2d", "builtin:sumo2d", ["zero"], 256, eval_episodes=4, victim_stochastic=False)
    ev = _evaluate_round(s, "builtin:sumo2d", "builtin:sumo2d", [], None)
    rows = {row["kind"]: row for row in ev["rows"]}
    assert [row["kind"] for row in ev["rows"]] == ["reference", "reference", "original victim"]
    mirror = rows["original victim"]
    assert mirror["opponent"] == "victim:builtin:sumo2d" and mirror["original"] == mirror["hardened"]
    # the victim in the attacker's seat acts as the victim does on the same observation
    game = make_game("sumo2d")
    victim_obs, attacker_obs = game.reset(seed=5)
    seat = resolve_attacker("victim:builtin:sumo2d", game)
    np.testing.assert_array_equal(seat.single(attacker_obs), load_victim("builtin:sumo2d", game).act(attacker_obs))
    with pytest.raises(ArcsError, match="not symmetric"):
        resolve_attacker("victim:builtin:pass2d", make_game("pass2d"))


def test_a_victim_file_of_another_kind_is_refused_before_a_run_folder_exists(tmp_path, capsys):
    policy = MLPPolicy.load(builtin_dir() / "pass2d.npz")
    policy.meta = {**policy.meta, "kind": "tabular"}
    policy.save(tmp_path / "odd.npz")
    out = tmp_path / "run"
    assert main(["harden", "--game", "pass2d", "--victim", f"npz:{tmp_path / 'odd.npz'}", "--attackers", "zero",
                 "--reattack", "none", "--out", str(out)]) == 2
    assert "tabular export" in capsys.readouterr().err and not out.exists()


def test_a_q_network_victim_is_fine_tuned_with_dqn_and_written_back_as_one(tmp_path):
    pytest.importorskip("highway_env")
    from arcs.harden import loop
    from arcs.harden.learner import HardenDQN
    from arcs.harden.loop import HardenSettings

    game = make_game("highway-merge")
    venv = _venv_discrete("highway-merge")
    model, _ = load_learner("builtin:highway-merge-dqn", venv, HardenPPO(), 0, game=game,
                            dqn=HardenDQN(learning_starts=64))
    original = load_victim("builtin:highway-merge-dqn", game)
    obs, _ = game.reset(seed=3)
    for _ in range(5):  # the DQN acts greedily as the victim does
        assert int(model.predict(obs, deterministic=True)[0]) == int(original.act(obs))
        obs = game.step(original.act(obs), np.asarray(0)).victim_obs
    s = HardenSettings("highway-merge", "builtin:highway-merge-dqn", ["zero"], 256, n_envs=2, mix={"zero": 1.0},
                       ppo=HardenPPO(n_steps=64), dqn=HardenDQN(learning_starts=64, train_freq=4))
    s.validate()
    specs = loop._finetune_victim(s, "builtin:highway-merge-dqn", [], tmp_path / "victim", 0, lambda *_: None)
    assert specs["sb3"].endswith("&algo=dqn") and specs["npz"].startswith("npz:")
    hardened = load_victim(specs["npz"], game)
    assert type(hardened).__name__ == "QNetVictim"
    assert int(hardened.act(obs)) in range(game.victim_action_space.n)
    sb3 = load_victim(specs["sb3"], game)
    assert int(sb3.act(obs)) == int(hardened.act(obs))
    rows = (tmp_path / "victim" / "metrics.jsonl").read_text().splitlines()
    assert len(rows) == 2  # one row per 128 steps (n_steps x envs), not per DQN collection of train_freq steps
