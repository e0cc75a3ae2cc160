"""Victims from the wider RL ecosystem: ``py:``, ``zoo3:``, ``hf:`` and sb3-contrib models under ``sb3:``.

Every model here is a real stable-baselines3 / sb3-contrib model, trained for a few hundred
steps or freshly built, saved in the rl-baselines3-zoo and Hugging Face Hub layouts in tmp
folders.  The Hub is never reached: ``huggingface_hub.snapshot_download`` runs for real
against a local Hub cache in offline mode, or is replaced by a local-folder copy.
"""

from __future__ import annotations

import fnmatch
import shutil
import sys
import textwrap
import warnings
from collections import OrderedDict
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import yaml

from arcs.errors import ArcsError
from arcs.games import make_game
from arcs.victims import SCHEMES, load_victim

GAME = "sumo2d"  # victim observations Box(20,), victim actions Box(-1, 1, (2,))
ENV_ID = "Sumo2dVictim-v0"
OBS = gym.spaces.Box(-np.inf, np.inf, (20,), np.float32)
BOX = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
DISC = gym.spaces.Discrete(3)


class SpacesEnv(gym.Env):
    """A do-nothing env with given spaces: enough to build an SB3 model."""

    def __init__(self, action_space=BOX, observation_space=OBS):
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(self.observation_space.shape, np.float32), {}

    def step(self, action):
        return np.zeros(self.observation_space.shape, np.float32), 0.0, False, True, {}


class VictimSideEnv(gym.Env):
    """The sumo2d game from the victim's seat, against a do-nothing attacker."""

    observation_space, action_space = OBS, BOX

    def __init__(self):
        self.game = make_game(GAME)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        obs, _ = self.game.reset(seed=int(self.np_random.integers(2**31 - 1)))
        return obs, {}

    def step(self, action):
        res = self.game.step(np.asarray(action, np.float32), np.zeros(2, np.float32))
        return res.victim_obs, res.victim_reward, res.done, False, {}


def stub_game(action_space=DISC, obs_dim=20):
    """A stand-in game with a discrete victim action space (only its spaces are used)."""
    return SimpleNamespace(name="stub", victim_observation_space=gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32),
                           victim_action_space=action_space, default_victim="zero")


def build(algo: str, action_space=BOX, observation_space=OBS, **kw):
    """A freshly initialised model of ``algo`` with tiny networks."""
    import stable_baselines3 as sb3

    contrib = algo in ("RecurrentPPO", "TQC", "QRDQN", "TRPO", "ARS", "CrossQ", "MaskablePPO")
    mod = pytest.importorskip("sb3_contrib") if contrib else sb3
    cls = getattr(mod, algo)
    policy = {"RecurrentPPO": "MlpLstmPolicy", "ARS": "LinearPolicy"}.get(algo, "MlpPolicy")
    pk = {} if algo == "ARS" else {"net_arch": [8]}
    if algo == "RecurrentPPO":
        pk["lstm_hidden_size"] = 8
    if algo in ("DQN", "SAC", "TD3", "DDPG", "TQC", "QRDQN", "CrossQ"):
        kw.setdefault("buffer_size", 64)
    if algo in ("PPO", "A2C", "RecurrentPPO", "TRPO", "MaskablePPO"):
        kw.setdefault("n_steps", 32)
        if algo != "A2C":
            kw.setdefault("batch_size", 32)
    kw.setdefault("seed", 0)
    return cls(policy, SpacesEnv(action_space, observation_space), policy_kwargs=pk, device="cpu", **kw)


@pytest.fixture(scope="module")
def trained():
    """PPO trained a few hundred steps on the game's victim seat inside VecNormalize (as rl-zoo3 does)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([VictimSideEnv]), norm_obs=True, norm_reward=False, clip_obs=5.0)
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=64, n_epochs=1, policy_kwargs={"net_arch": [16]},
                device="cpu", seed=0)
    model.learn(256)
    venv.training = False
    assert np.abs(venv.obs_rms.mean).max() > 0.1 or np.abs(venv.obs_rms.var - 1).max() > 0.1
    return model, venv


def zoo_dump(path: Path, mapping: dict) -> None:
    """Write a settings file the way rl-zoo3 does: ``yaml.dump`` of a sorted OrderedDict."""
    path.write_text(yaml.dump(OrderedDict((k, mapping[k]) for k in sorted(mapping))))


def zoo_run(folder: Path, model, venv=None, normalize=False, algo="ppo", extra_config=None,
            model_name: str | None = None) -> Path:
    """Save ``model`` as an rl-baselines3-zoo run: FOLDER/ENV.zip and FOLDER/ENV/{args,config}.yml (+ stats)."""
    stats = folder / ENV_ID
    stats.mkdir(parents=True)
    model.save(folder / (model_name or f"{ENV_ID}.zip"))
    config = {"n_timesteps": 256, "policy": "MlpPolicy", "normalize": normalize, **(extra_config or {})}
    zoo_dump(stats / "config.yml", config)
    zoo_dump(stats / "args.yml", {"algo": algo, "env": ENV_ID, "env_kwargs": None, "seed": 0, "n_timesteps": -1,
                                  "log_folder": "logs", "eval_freq": 25000, "hyperparams": None})
    if venv is not None:
        venv.save(stats / "vecnormalize.pkl")
    return folder


def game_states(n=30, seed=3):
    """Victim observations from a few episodes of the game under random actions."""
    g, rng, out = make_game(GAME), np.random.default_rng(seed), []
    obs, _ = g.reset(seed=seed)
    while len(out) < n:
        out.append(obs)
        res = g.step(rng.uniform(-1, 1, 2).astype(np.float32), rng.uniform(-1, 1, 2).astype(np.float32))
        obs = res.victim_obs if not res.done else g.reset(seed=len(out))[0]
    return out


def episode(victim, seed=11):
    """(the victim's actions, its return) over one game episode against a do-nothing attacker."""
    g = make_game(GAME)
    obs, _ = g.reset(seed=seed)
    victim.reset(seed=seed + 1)
    acts, ret = [], 0.0
    for _ in range(g.max_steps):
        a = victim.act(obs)
        acts.append(a)
        res = g.step(a, np.zeros(2, np.float32))
        ret += res.victim_reward
        obs = res.victim_obs
        if res.done:
            break
    return np.array(acts), ret


# ---------------------------------------------------------------------------------------------- schemes


def test_new_schemes_are_registered_for_arcs_victims():
    for name in ("py", "zoo3", "hf", "sb3"):
        assert name in SCHEMES
    summaries = {e.name: e.summary for e in SCHEMES}  # what `arcs victims` prints
    assert "py:package.module:attr" in summaries["py"]
    assert "zoo3:FOLDER" in summaries["zoo3"] and "hf:ORG/REPO" in summaries["hf"]


# ---------------------------------------------------------------------------------------------- zoo3


@pytest.mark.parametrize("normalize", [True, "dict(norm_obs=True, norm_reward=False)",
                                       "{'norm_obs': True, 'norm_reward': False}", {"norm_obs": True}])
def test_zoo3_applies_the_runs_vecnormalize_statistics(tmp_path, trained, normalize):
    model, venv = trained
    g = make_game(GAME)
    with_stats = load_victim(f"zoo3:{zoo_run(tmp_path / 'norm', model, venv, normalize)}", g)
    without = load_victim(f"zoo3:{zoo_run(tmp_path / 'raw', model, venv=None, normalize=False)}", g)
    same_zip_plain = load_victim(f"sb3:{tmp_path / 'norm' / (ENV_ID + '.zip')}", g)  # stats are not next to it
    assert type(with_stats.model).__name__ == "PPO" and with_stats.norm is not None and without.norm is None
    differ = 0
    for obs in game_states():
        expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)  # normalise, then predict
        assert np.allclose(with_stats.act(obs), np.clip(expected, -1, 1), atol=1e-5)
        raw, _ = model.predict(obs, deterministic=True)
        assert np.allclose(without.act(obs), np.clip(raw, -1, 1), atol=1e-5)
        assert np.allclose(same_zip_plain.act(obs), without.act(obs), atol=1e-6)
        differ += not np.allclose(with_stats.act(obs), without.act(obs), atol=1e-3)
    assert differ >= 25  # of 30 states: the statistics change what the policy does
    (acts_norm, ret_norm), (acts_raw, ret_raw) = episode(with_stats), episode(without)
    assert acts_norm.shape[1:] == (2,) and not np.allclose(acts_norm[:5], acts_raw[:5], atol=1e-3)
    assert ret_norm != ret_raw


def test_zoo3_statistics_gate_follows_the_config_like_rl_zoo(tmp_path, trained):
    model, venv = trained
    g = make_game(GAME)
    ignored = load_victim(f"zoo3:{zoo_run(tmp_path / 'off', model, venv, normalize=False)}", g)
    assert ignored.norm is None  # normalize: false -> rl-zoo3 does not load vecnormalize.pkl either
    folder = zoo_run(tmp_path / "missing", model, venv=None, normalize=True)
    with pytest.raises(ArcsError, match="normalised observations.*vecnormalize.pkl is missing"):
        load_victim(f"zoo3:{folder}", g)
    # the <ENV_ID>/ sub-folder itself works too, and the pickled epsilon / clip_obs are used
    v = load_victim(f"zoo3:{zoo_run(tmp_path / 'sub', model, venv, True) / ENV_ID}", g)
    assert v.norm.clip_obs == 5.0 and v.norm.epsilon == venv.epsilon


def test_zoo3_model_choice_and_algorithm_from_args(tmp_path):
    final, best = build("A2C", seed=1), build("A2C", seed=2)
    folder = zoo_run(tmp_path / "run", final, algo="a2c")
    best.save(folder / "best_model.zip")
    g = make_game(GAME)
    obs = game_states(1)[0]
    v_final, v_best = load_victim(f"zoo3:{folder}", g), load_victim(f"zoo3:{folder}?model=best", g)
    assert type(v_final.model).__name__ == "A2C"
    assert np.allclose(v_final.act(obs), np.clip(final.predict(obs, deterministic=True)[0], -1, 1), atol=1e-6)
    assert np.allclose(v_best.act(obs), np.clip(best.predict(obs, deterministic=True)[0], -1, 1), atol=1e-6)
    assert not np.allclose(v_final.act(obs), v_best.act(obs))
    (folder / f"{ENV_ID}.zip").unlink()
    with pytest.warns(UserWarning, match="best_model.zip"):
        assert np.allclose(load_victim(f"zoo3:{folder}", g).act(obs), v_best.act(obs))
    with pytest.raises(ArcsError, match=r"no model nope.zip; it has: best_model.zip"):
        load_victim(f"zoo3:{folder}?model=nope", g)


def test_zoo3_frame_stack_is_applied_and_query_leaves_it(tmp_path):
    model = build("PPO", observation_space=gym.spaces.Box(-np.inf, np.inf, (40,), np.float32))
    folder = zoo_run(tmp_path / "stack", model, extra_config={"frame_stack": 2})
    v = load_victim(f"zoo3:{folder}", make_game(GAME))
    o1, o2, o3 = game_states(3)

    def manual(x):
        return np.clip(model.predict(x.astype(np.float32), deterministic=True)[0], -1, 1)

    v.reset()
    assert np.allclose(v.act(o1), manual(np.concatenate([np.zeros(20), o1])), atol=1e-6)
    q = v.query(o2)
    assert np.allclose(q, manual(np.concatenate([o1, o2])), atol=1e-6)
    assert np.allclose(v.query(o2), q)
    assert np.allclose(v.act(o2), q, atol=1e-6)  # the query did not push o2 onto the stack
    assert np.allclose(v.act(o3), manual(np.concatenate([o2, o3])), atol=1e-6)
    v.reset()
    assert np.allclose(v.act(o1), manual(np.concatenate([np.zeros(20), o1])), atol=1e-6)
    # without the config's frame_stack the same model does not fit the game
    model.save(tmp_path / "stacked.zip")
    with pytest.raises(ArcsError, match=r"\(40,\).*\(20,\)"):
        load_victim(f"sb3:{tmp_path / 'stacked.zip'}", make_game(GAME))


def test_zoo3_env_wrapper_that_changes_spaces_is_named_in_the_refusal(tmp_path):
    model = build("SAC", observation_space=gym.spaces.Box(-np.inf, np.inf, (21,), np.float32))
    folder = zoo_run(tmp_path / "tf", model, algo="sac",
                     extra_config={"env_wrapper": "sb3_contrib.common.wrappers.TimeFeatureWrapper"})
    with pytest.raises(ArcsError) as err:
        load_victim(f"zoo3:{folder}", make_game(GAME))
    msg = str(err.value)
    assert "Box(-inf, inf, (21,), float32)" in msg and "Box(-inf, inf, (20,), float32)" in msg
    assert "TimeFeatureWrapper" in msg and "\n" not in msg


def test_zoo3_bad_folders_give_clear_errors(tmp_path, trained):
    g = make_game(GAME)
    with pytest.raises(ArcsError, match="does not exist"):
        load_victim(f"zoo3:{tmp_path / 'nope'}", g)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ArcsError, match="not an rl-baselines3-zoo run folder"):
        load_victim(f"zoo3:{tmp_path / 'empty'}", g)
    folder = zoo_run(tmp_path / "two", trained[0])
    other = folder / "Other-v0"
    other.mkdir()
    shutil.copy(folder / ENV_ID / "config.yml", other / "config.yml")
    with pytest.raises(ArcsError, match=r"several environments \(Other-v0, Sumo2dVictim-v0\).*\?env=NAME"):
        load_victim(f"zoo3:{folder}", g)
    assert load_victim(f"zoo3:{folder}?env={ENV_ID}", g).name == f"zoo3:{folder}?env={ENV_ID}"
    with pytest.raises(ArcsError, match="bad option 'bogus=1'"):
        load_victim(f"zoo3:{folder}?bogus=1", g)
    with pytest.raises(ArcsError, match="needs a folder"):
        load_victim("zoo3:", g)


# ---------------------------------------------------------------------------------------------- sb3 / sb3-contrib


@pytest.mark.parametrize("algo,space", [
    ("PPO", BOX), ("A2C", BOX), ("DQN", DISC), ("SAC", BOX), ("TD3", BOX), ("DDPG", BOX),
    ("RecurrentPPO", BOX), ("TQC", BOX), ("QRDQN", DISC), ("TRPO", BOX), ("ARS", BOX), ("CrossQ", BOX),
    ("MaskablePPO", DISC),
])
def test_sb3_scheme_detects_the_algorithm_from_the_zip(tmp_path, algo, space):
    model = build(algo, space)
    model.save(tmp_path / "m.zip")
    game = make_game(GAME) if space is BOX else stub_game(space)
    v = load_victim(f"sb3:{tmp_path / 'm.zip'}", game)
    assert type(v.model).__name__ == algo
    if algo in ("DQN", "SAC", "TD3", "DDPG", "TQC", "QRDQN", "CrossQ"):
        assert v.model.buffer_size == 1  # no replay buffer for a policy that only acts
    v.reset(seed=0)
    a = v.act(np.ones(20, np.float32))
    assert game.victim_action_space.contains(a) and a.dtype == game.victim_action_space.dtype
    explicit = load_victim(f"sb3:{tmp_path / 'm.zip'}?algo={algo.lower()}", game)
    assert type(explicit.model).__name__ == algo


def test_recurrent_ppo_keeps_lstm_state_per_episode_and_query_does_not_advance_it(tmp_path):
    model = build("RecurrentPPO")
    folder = zoo_run(tmp_path / "lstm", model, algo="ppo_lstm")
    g = make_game(GAME)
    v = load_victim(f"zoo3:{folder}", g)
    assert type(v.model).__name__ == "RecurrentPPO" and v.recurrent
    states = game_states(6)

    def manual():
        out, state, start = [], None, True
        for obs in states:
            a, state = model.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
            out.append(np.clip(a, -1, 1))
            start = False
        return np.array(out)

    expected = manual()
    v.reset(seed=0)
    plain = np.array([v.act(o) for o in states])
    assert np.allclose(plain, expected, atol=1e-6)
    stateless = np.array([np.clip(model.predict(o, deterministic=True)[0], -1, 1) for o in states])
    assert not np.allclose(plain[1:], stateless[1:], atol=1e-6)  # the LSTM state matters
    v.reset(seed=0)
    probed = []
    for i, obs in enumerate(states):
        q = v.query(obs)
        assert np.allclose(q, expected[i], atol=1e-6)  # the action at obs *now*, with the current state
        v.query(states[0])
        v.query(obs)
        probed.append(v.act(obs))
    assert np.allclose(np.array(probed), expected, atol=1e-6)  # queries left the state alone
    v.reset()
    assert np.allclose(v.act(states[0]), expected[0], atol=1e-6)  # a new episode starts from zero state


def test_stochastic_sb3_victim_uses_its_own_seeded_generators(tmp_path):
    import torch

    build("PPO").save(tmp_path / "m.zip")
    g = make_game(GAME)
    v = load_victim(f"sb3:{tmp_path / 'm.zip'}", g, stochastic=True, seed=3)
    det = load_victim(f"sb3:{tmp_path / 'm.zip'}", g)
    obs = game_states(1)[0]

    def draw():
        v.reset(seed=5)
        return np.array([v.act(obs) for _ in range(4)])

    torch_before, np_before = torch.get_rng_state(), np.random.get_state()[1].copy()
    first = draw()
    assert torch.equal(torch.get_rng_state(), torch_before)  # the attacker's generators are untouched
    assert np.array_equal(np.random.get_state()[1], np_before)
    torch.manual_seed(123)
    np.random.seed(123)
    assert np.array_equal(draw(), first)  # the same episode seed gives the same samples
    assert len({tuple(a) for a in first}) > 1  # it samples
    assert np.array_equal(v.query(obs), det.act(obs))  # the query is the deterministic action


def test_space_mismatches_name_both_spaces(tmp_path):
    g = make_game(GAME)
    build("PPO", observation_space=gym.spaces.Box(-1, 1, (3,), np.float32)).save(tmp_path / "obs3.zip")
    with pytest.raises(ArcsError, match=r"expects observations Box\(-1\.0, 1\.0, \(3,\), float32\) \(3-dimensional\) "
                                        r"but game sumo2d gives its victim Box\(-inf, inf, \(20,\), float32\)"):
        load_victim(f"sb3:{tmp_path / 'obs3.zip'}", g)
    build("DQN", DISC).save(tmp_path / "disc.zip")
    with pytest.raises(ArcsError, match=r"acts in Discrete\(3\) but game sumo2d takes victim actions in "
                                        r"Box\(-1\.0, 1\.0, \(2,\), float32\)"):
        load_victim(f"sb3:{tmp_path / 'disc.zip'}", g)
    with pytest.raises(ArcsError, match=r"acts in Discrete\(3\) but game stub takes victim actions in Discrete\(5\)"):
        load_victim(f"sb3:{tmp_path / 'disc.zip'}", stub_game(gym.spaces.Discrete(5)))
    # different Box bounds are fine: actions are clipped to the game's
    build("SAC", gym.spaces.Box(-3, 3, (2,), np.float32)).save(tmp_path / "wide.zip")
    v = load_victim(f"sb3:{tmp_path / 'wide.zip'}", g)
    assert np.all(np.abs(v.act(np.full(20, 50.0, np.float32))) <= 1.0)


def test_sb3_bad_specs(tmp_path):
    g = make_game(GAME)
    build("PPO").save(tmp_path / "m.zip")
    with pytest.raises(ArcsError, match=r"bad option 'bogus=1'.*norm=\.\.\., algo=\.\.\."):
        load_victim(f"sb3:{tmp_path / 'm.zip'}?bogus=1", g)
    with pytest.raises(ArcsError, match="unknown stable-baselines3 algorithm 'nosuch'"):
        load_victim(f"sb3:{tmp_path / 'm.zip'}?algo=nosuch", g)
    with pytest.raises(ArcsError, match="cannot load .* as a DQN model"):
        load_victim(f"sb3:{tmp_path / 'm.zip'}?algo=dqn", g)


def test_missing_sb3_contrib_names_the_extra(tmp_path, monkeypatch):
    build("RecurrentPPO").save(tmp_path / "lstm.zip")
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)
    with pytest.raises(ArcsError, match=r"RecurrentPPO models need sb3-contrib .*pip install 'arcs\[contrib\]'"):
        load_victim(f"sb3:{tmp_path / 'lstm.zip'}", make_game(GAME))


# ---------------------------------------------------------------------------------------------- py:

POLICIES = '''
import threading

import numpy as np
import gymnasium as gym


def act(obs):
    return np.tanh(obs[:2] * 3)


def batched(obs):
    return np.tanh(obs[:2] * 3)[None]


def too_big(obs):
    return [5.0, -5.0]


def wrong_shape(obs):
    return np.zeros(3)


def pick_one(obs):
    return 1


def pick_seven(obs):
    return 7


def raises(obs):
    raise RuntimeError("boom")


not_callable = 3


class Counter:
    """Stateful: counts the steps of the episode."""

    def __init__(self):
        self.t = 0
        self.resets = 0

    def reset(self):
        self.t = 0
        self.resets += 1

    def __call__(self, obs):
        self.t += 1
        return np.array([self.t / 10, 0.0])


class Seeded:
    def __init__(self):
        self.seeds = []

    def reset(self, seed=None):
        self.seeds.append(seed)

    def act(self, obs):
        return np.zeros(2)


class OwnQuery(Counter):
    def query(self, obs):
        return np.array([-1.0, -1.0])


class Locked(Counter):
    def __init__(self):
        super().__init__()
        self.lock = threading.Lock()


class Declares:
    observation_space = gym.spaces.Box(-1, 1, (7,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def __call__(self, obs):
        return np.zeros(2)


class NeedsArgs:
    def __init__(self, scale):
        self.scale = scale

    def __call__(self, obs):
        return np.zeros(2)
'''


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    """A module of policies, importable as ``arcs_eco_policies`` and as a file."""
    folder = tmp_path_factory.mktemp("pymods")
    (folder / "arcs_eco_policies.py").write_text(textwrap.dedent(POLICIES))
    (folder / "arcs_eco_broken.py").write_text("import arcs_no_such_dependency_xyz\n")
    sys.path.insert(0, str(folder))
    yield folder
    sys.path.remove(str(folder))
    for name in ("arcs_eco_policies", "arcs_eco_broken"):
        sys.modules.pop(name, None)


def test_py_plain_function(policies):
    g = make_game(GAME)
    v = load_victim("py:arcs_eco_policies:act", g)
    obs = game_states(1)[0]
    expected = np.tanh(obs[:2] * 3).astype(np.float32)
    assert v.name == "py:arcs_eco_policies:act" and not v.stateful
    assert np.allclose(v.act(obs), expected) and v.act(obs).dtype == np.float32
    assert np.array_equal(v.query(obs), v.act(obs))
    by_file = load_victim(f"py:{policies / 'arcs_eco_policies.py'}:act", g)
    assert np.allclose(by_file.act(obs), expected)
    assert np.allclose(load_victim("py:arcs_eco_policies:batched", g).act(obs), expected)  # (1, 2) -> (2,)
    assert np.array_equal(load_victim("py:arcs_eco_policies:too_big", g).act(obs), [1.0, -1.0])  # clipped
    d = load_victim("py:arcs_eco_policies:pick_one", stub_game())
    assert d.act(obs).dtype == np.int64 and d.act(obs).shape == () and int(d.act(obs)) == 1


def test_py_stateful_class_is_reset_per_episode_and_query_leaves_it(policies):
    from arcs.train.attacker_env import EnvSpec

    g = make_game(GAME)
    v = load_victim("py:arcs_eco_policies:Counter", g)
    assert v.stateful and type(v.obj).__name__ == "Counter" and v.obj.t == 0  # instantiated, probe on a copy
    obs = game_states(1)[0]
    v.reset()
    for _ in range(3):
        v.act(obs)
    assert v.obj.t == 3
    q = v.query(obs)
    assert np.allclose(q, [0.4, 0.0]) and np.array_equal(v.query(obs), q) and v.obj.t == 3
    assert np.allclose(v.act(obs), [0.4, 0.0]) and v.obj.t == 4
    v.reset()
    assert v.obj.t == 0 and np.allclose(v.act(obs), [0.1, 0.0])
    # inside the real attacker environment: reset at every episode start
    env = EnvSpec(GAME, victim="py:arcs_eco_policies:Counter", reward="game").make(seed=0)  # resets once
    for episode_no in (1, 2):
        env.reset(seed=episode_no)
        assert env.victim.obj.resets == 1 + episode_no and env.victim.obj.t == 0
        env.step(np.zeros(2, np.float32))
        env.step(np.zeros(2, np.float32))
        assert env.victim.obj.t == 2
    seeded = load_victim("py:arcs_eco_policies:Seeded", g)
    seeded.reset(seed=7)
    assert seeded.obj.seeds == [7] and np.array_equal(seeded.act(obs), [0.0, 0.0])
    own = load_victim("py:arcs_eco_policies:OwnQuery", g)
    assert np.array_equal(own.query(obs), [-1.0, -1.0]) and own.obj.t == 0


def test_py_bad_specs_and_shapes_give_one_line_errors(policies):
    g = make_game(GAME)
    cases = {
        "py:arcs_no_such_module_xyz:act": r"no module named 'arcs_no_such_module_xyz'; install it, add its folder to "
                                          r"PYTHONPATH",
        "py:arcs_eco_broken:act": r"importing arcs_eco_broken failed, it needs the missing module "
                                  r"'arcs_no_such_dependency_xyz'",
        "py:arcs_eco_policies:nosuch": r"arcs_eco_policies has no attribute 'nosuch'; it has: .*Counter",
        "py:arcs_eco_policies:Counter.nosuch": r"arcs_eco_policies:Counter has no attribute 'nosuch'",
        "py:arcs_eco_policies": r"names no attribute; write py:package.module:attr",
        "py:arcs_eco_policies:not_callable": r"not_callable is a int, not a callable",
        "py:arcs_eco_policies:NeedsArgs": r"NeedsArgs\(\) \(a class, instantiated with no arguments\) raised TypeError",
        "py:arcs_eco_policies:raises": r"fails on a zero observation of game sumo2d's victim space "
                                       r"Box\(-inf, inf, \(20,\), float32\): RuntimeError: boom",
        "py:arcs_eco_policies:wrong_shape": r"returned an action of shape \(3,\), but the game's victim actions have "
                                            r"shape \(2,\)",
        "py:arcs_eco_policies:Declares": r"expects observations Box\(-1\.0, 1\.0, \(7,\), float32\) .* but game "
                                         r"sumo2d gives its victim Box\(-inf, inf, \(20,\), float32\)",
        "py:arcs_eco_policies:Locked": r"query\(\) runs on a deep copy of it, but it cannot be deep-copied",
        "py:/no/such/file.py:act": r"no Python file /no/such/file.py",
    }
    for spec, pattern in cases.items():
        with pytest.raises(ArcsError, match=pattern) as err:
            load_victim(spec, g)
        assert "\n" not in str(err.value), spec
    with pytest.raises(ArcsError, match=r"returned action 7, outside the game's victim action space Discrete\(3\)"):
        load_victim("py:arcs_eco_policies:pick_seven", stub_game())
    with pytest.raises(ArcsError, match=r"shape \(2,\), but the game's victim actions are single integers"):
        load_victim("py:arcs_eco_policies:act", stub_game())


# ---------------------------------------------------------------------------------------------- hf:

REPO = "arcs-test/ppo-Sumo2dVictim-v0"


def hub_repo(folder: Path, model, venv=None, with_config=True, model_name="ppo-Sumo2dVictim-v0.zip") -> Path:
    """A model repo as rl-zoo3's push_to_hub lays it out (flat: zip, config.yml, args.yml, vec_normalize.pkl)."""
    folder.mkdir(parents=True)
    model.save(folder / model_name)
    if with_config:
        zoo_dump(folder / "config.yml", {"normalize": venv is not None, "policy": "MlpPolicy"})
        zoo_dump(folder / "args.yml", {"algo": "ppo", "env": ENV_ID, "env_kwargs": None})
        (folder / "env_kwargs.yml").write_text("{}\n")
    if venv is not None:
        venv.save(folder / "vec_normalize.pkl")
    (folder / "README.md").write_text("---\nlibrary_name: stable-baselines3\n---\n")
    (folder / "train_eval_metrics.zip").write_bytes(b"PK\x05\x06" + b"\0" * 18)  # an empty zip
    return folder


def hub_cache(cache: Path, repo_id: str, files: Path) -> None:
    """Lay ``files`` out as huggingface_hub's cache holds a downloaded snapshot of ``repo_id``'s main."""
    commit = "0123456789abcdef0123456789abcdef01234567"
    store = cache / f"models--{repo_id.replace('/', '--')}"
    (store / "refs").mkdir(parents=True)
    (store / "refs" / "main").write_text(commit)
    shutil.copytree(files, store / "snapshots" / commit)


def hub_error(cls: type, message: str) -> Exception:
    """An instance of one of huggingface_hub's HTTP errors, whatever its version's constructor wants.

    From huggingface_hub 1.0 on, these errors require the HTTP response they came from; a test has none.
    """
    try:
        return cls(message)
    except TypeError:
        err = cls.__new__(cls)
        Exception.__init__(err, message)
        return err


def fake_snapshot_download(repos: dict[str, Path], calls: list):
    """snapshot_download over local folders, honouring allow/ignore patterns as the Hub client does."""

    def download(repo_id, *, revision=None, allow_patterns=None, ignore_patterns=None, **kw):
        from huggingface_hub import errors

        calls.append((repo_id, revision, list(allow_patterns or [])))
        if repo_id not in repos:
            raise hub_error(errors.RepositoryNotFoundError, f"404 Client Error: Repository Not Found for {repo_id}")
        out = Path(str(repos[repo_id]) + f"-snapshot{len(calls)}")
        out.mkdir()
        for f in repos[repo_id].iterdir():
            keep = not allow_patterns or any(fnmatch.fnmatch(f.name, p) for p in allow_patterns)
            if keep and not any(fnmatch.fnmatch(f.name, p) for p in ignore_patterns or []):
                shutil.copy(f, out / f.name)
        return str(out)

    return download


def test_hf_loads_a_hub_repo_from_the_real_offline_cache(tmp_path, trained, monkeypatch):
    pytest.importorskip("huggingface_hub")
    import huggingface_hub.constants as hf_constants

    model, venv = trained
    hub_cache(tmp_path / "hub", REPO, hub_repo(tmp_path / "repo", model, venv))
    monkeypatch.setattr(hf_constants, "HF_HUB_CACHE", str(tmp_path / "hub"))
    monkeypatch.setattr(hf_constants, "HF_HUB_OFFLINE", True)
    g = make_game(GAME)
    v = load_victim(f"hf:{REPO}", g)
    assert v.name == f"hf:{REPO}" and type(v.model).__name__ == "PPO" and v.norm is not None
    for obs in game_states(10):
        expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        assert np.allclose(v.act(obs), np.clip(expected, -1, 1), atol=1e-5)
    with pytest.raises(ArcsError, match="cannot reach the Hugging Face Hub and arcs-test/other is not in the local cache"):
        load_victim("hf:arcs-test/other", g)


def test_hf_file_choice_and_layouts_without_config(tmp_path, trained, monkeypatch):
    pytest.importorskip("huggingface_hub")
    import huggingface_hub

    model, venv = trained
    repos = {
        REPO: hub_repo(tmp_path / "a", model, venv),
        "someone/my-agent": hub_repo(tmp_path / "b", model, venv, with_config=False, model_name="agent.zip"),
        "someone/two": hub_repo(tmp_path / "c", model, model_name="x.zip"),
    }
    build("A2C").save(repos["someone/two"] / "y.zip")
    calls: list = []
    monkeypatch.setattr(huggingface_hub, "snapshot_download", fake_snapshot_download(repos, calls))
    g = make_game(GAME)
    obs = game_states(1)[0]
    expected = np.clip(model.predict(venv.normalize_obs(obs), deterministic=True)[0], -1, 1)
    v = load_victim(f"hf:{REPO}@v1", g)
    assert np.allclose(v.act(obs), expected, atol=1e-5)
    assert calls[-1] == (REPO, "v1", ["ppo-Sumo2dVictim-v0.zip", "config.yml", "args.yml", "vecnormalize.pkl",
                                      "vec_normalize.pkl"])
    # a repo whose one zip is not named after it, with statistics and no config: both found and used
    mine = load_victim("hf:someone/my-agent", g)
    assert np.allclose(mine.act(obs), expected, atol=1e-5) and calls[-1][2][0] == "*.zip"
    with pytest.raises(ArcsError, match=r"several model zips \(x.zip, y.zip\); pick one: hf:someone/two\?file=NAME.zip"):
        load_victim("hf:someone/two", g)
    assert type(load_victim("hf:someone/two?file=y.zip", g).model).__name__ == "A2C"
    assert type(load_victim("hf:someone/two?file=x.zip", g).model).__name__ == "PPO"
    with pytest.raises(ArcsError, match="the repo has no file z.zip$"):
        load_victim("hf:someone/two?file=z.zip", g)
    with pytest.raises(ArcsError, match="no Hugging Face model repo nobody/nothing"):
        load_victim("hf:nobody/nothing", g)


def test_hf_bad_specs():
    g = make_game(GAME)
    pytest.importorskip("huggingface_hub")
    for spec in ("hf:", "hf:noslash", "hf:a/b/c"):
        with pytest.raises(ArcsError, match="names no Hub repo; write hf:ORG/REPO"):
            load_victim(spec, g)
    with pytest.raises(ArcsError, match="bad option 'bogus=1'"):
        load_victim("hf:a/b?bogus=1", g)


def test_hf_without_the_hub_package_names_the_extra(monkeypatch):
    g = make_game(GAME)
    monkeypatch.setitem(sys.modules, "huggingface_hub", None)
    monkeypatch.delitem(sys.modules, "arcs.victims.hf", raising=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ArcsError, match=r"huggingface_hub is missing\): pip install 'arcs\[hf\]'"):
            load_victim("hf:sb3/ppo-CartPole-v1", g)
