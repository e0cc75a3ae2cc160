import numpy as np
import pytest

from arcs.errors import ArcsError, UnknownNameError
from arcs.games import make_game
from arcs.victims import builtin_dir, builtin_names, load_victim
from arcs.victims.mlp import MLPPolicy, export_sb3_policy


def test_zero_and_random_victims():
    g = make_game("sumo2d")
    obs, _ = g.reset(seed=0)
    z = load_victim("zero", g)
    assert np.all(z.act(obs) == 0)
    r = load_victim("random", g, seed=1)
    a1 = r.act(obs)
    assert g.victim_action_space.contains(a1)
    q1, q2 = r.query(obs), r.query(obs)
    assert np.array_equal(q1, q2)  # the query is repeatable ...
    r2 = load_victim("random", g, seed=1)
    r2.act(obs)
    r.query(obs)
    assert np.array_equal(r.act(obs), r2.act(obs))  # ... and does not consume the play RNG


@pytest.mark.parametrize("game", ["sumo2d", "pass2d"])
def test_builtin_victims_are_shipped_and_load(game):
    assert game in builtin_names()
    g = make_game(game)
    v = load_victim(f"builtin:{game}", g)
    obs, _ = g.reset(seed=0)
    a = v.act(obs)
    assert a.shape == (2,) and np.all(np.abs(a) <= 1)
    assert np.array_equal(v.query(obs), v.act(obs))  # deterministic by default
    meta = v.policy.meta
    assert meta["game"] == game and meta["measured_against"]["zero"]["victim_win_rate"] >= 0.9


@pytest.mark.parametrize("name", builtin_names())
def test_every_shipped_victim_loads_for_its_game_and_is_competent(name):
    """Each file in the package's data folder (variants such as ``sumo2d-rush500k`` included) names
    its game, loads for it, and records a win rate of at least 0.9 against the zero attacker."""
    meta = MLPPolicy.load(builtin_dir() / f"{name}.npz").meta
    victim = load_victim(f"builtin:{name}", make_game(meta["game"]))
    assert victim.name == f"builtin:{name}"
    assert meta["measured_against"]["zero"]["victim_win_rate"] >= 0.9


def test_default_victim_is_used_when_none_given():
    g = make_game("sumo2d")
    assert load_victim(None, g).name == "builtin:sumo2d"


def test_stochastic_victim_samples_but_query_stays_deterministic():
    g = make_game("sumo2d")
    v = load_victim("builtin:sumo2d", g, stochastic=True, seed=0)
    obs, _ = g.reset(seed=0)
    for _ in range(g.max_steps):  # find a state whose mean action is not clipped to the bounds
        if np.all(np.abs(v.policy.mean(obs)) < 0.8):
            break
        obs = g.step(v.query(obs), np.zeros(2)).victim_obs
    acts = {tuple(np.round(v.act(obs), 5)) for _ in range(5)}
    assert len(acts) > 1
    assert np.array_equal(v.query(obs), v.query(obs))


def test_bad_victim_specs_give_clear_errors(tmp_path):
    g = make_game("sumo2d")
    with pytest.raises(UnknownNameError, match="victim scheme"):
        load_victim("nosuch:thing", g)
    with pytest.raises(ArcsError, match="no built-in victim"):
        load_victim("builtin:nope", g)
    with pytest.raises(ArcsError, match=r"expects observations Box\(-inf, inf, \(19,\), float32\) \(19-dimensional\) but game sumo2d gives its victim Box\(.*\(20,\)"):
        load_victim("builtin:pass2d", g)
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ArcsError, match="not a stable-baselines3 model"):
        load_victim(f"sb3:{bad}", g)
    with pytest.raises(ArcsError, match="does not exist"):
        load_victim(f"sb3:{tmp_path / 'missing.zip'}", g)
    junk = tmp_path / "junk.npz"
    np.savez(junk, x=np.zeros(3))
    with pytest.raises(ArcsError, match="not an arcs MLP victim"):
        MLPPolicy.load(junk)


def _tiny_sb3(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from arcs.train.attacker_env import EnvSpec

    spec = EnvSpec("sumo2d", victim="zero", reward="game")
    venv = VecNormalize(DummyVecEnv([lambda: spec.make(seed=0)]))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=32, n_epochs=1, device="cpu",
                policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(128)
    model.save(tmp_path / "m.zip")
    venv.save(tmp_path / "m_vecnormalize.pkl")
    return model, venv


def test_sb3_victim_applies_vecnormalize_and_matches_model(tmp_path):
    model, venv = _tiny_sb3(tmp_path)
    g = make_game("sumo2d")
    v = load_victim(f"sb3:{tmp_path / 'm.zip'}", g)
    assert v.norm is not None  # found next to the model
    obs, _ = g.reset(seed=5)
    expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    assert np.allclose(v.act(obs), expected, atol=1e-5)
    v2 = load_victim(f"sb3:{tmp_path / 'm.zip'}?norm={tmp_path / 'm_vecnormalize.pkl'}", g)
    assert np.allclose(v2.act(obs), expected, atol=1e-5)


def test_export_of_an_sb3_policy_matches_its_deterministic_action(tmp_path):
    model, venv = _tiny_sb3(tmp_path)
    pol = export_sb3_policy(model, venv, {"game": "sumo2d"})
    pol.save(tmp_path / "p.npz")
    back = MLPPolicy.load(tmp_path / "p.npz")
    g = make_game("sumo2d")
    for seed in range(5):
        obs, _ = g.reset(seed=seed)
        expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        assert np.allclose(back.action(obs), expected, atol=1e-4)
