"""PettingZoo two-agent envs as arcs games: the adapter, name resolution, the example, training."""

from __future__ import annotations

import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo import AECEnv, ParallelEnv  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

from arcs.errors import ArcsError, UnknownNameError  # noqa: E402
from arcs.games import Outcome, make_game  # noqa: E402
from arcs.games.pettingzoo import PettingZooGame  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]  # the repository root


@pytest.fixture
def repo_on_path(monkeypatch):
    """The repository root on sys.path, so that ``examples.pz_tag`` imports."""
    monkeypatch.syspath_prepend(str(ROOT))


class Scripted(ParallelEnv):
    """Agents ``a`` and ``b``; each is done at its own step (``ends``, None = never) with its own
    final reward (``final``), by termination or, for agents in ``truncate``, truncation.
    Observations hold the step count; every step's actions are kept in ``received``."""

    metadata = {"name": "scripted"}
    render_mode = None

    def __init__(self, ends=None, final=None, truncate=(), agents=("a", "b"),
                 obs_space=None, act_space=None) -> None:
        self.possible_agents = list(agents)
        self.ends = ends or {a: None for a in agents}
        self.final = final or {a: 0.0 for a in agents}
        self.truncate = set(truncate)
        self._obs = obs_space or gym.spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
        self._act = act_space or gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.agents: list[str] = []
        self.received: list[dict] = []
        self.t = 0

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def reset(self, seed=None, options=None):
        self.t, self.received = 0, []
        self.agents = list(self.possible_agents)
        return {a: np.zeros(2, np.float32) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        assert set(actions) == set(self.agents), "actions only for the agents still in the game"
        self.received.append(dict(actions))
        self.t += 1
        ending = {a for a in self.agents if self.ends[a] == self.t}
        obs = {a: np.full(2, self.t, np.float32) for a in self.agents}
        rewards = {a: self.final[a] if a in ending else 0.0 for a in self.agents}
        terms = {a: a in ending and a not in self.truncate for a in self.agents}
        truncs = {a: a in ending and a in self.truncate for a in self.agents}
        infos = {a: {"step": self.t} for a in self.agents}
        self.agents = [a for a in self.agents if a not in ending]
        return obs, rewards, terms, truncs, infos


def play(game, victim_action=None, attacker_action=None, limit=50):
    """Step ``game`` from a reset until done; the list of step results."""
    game.reset(seed=0)
    results = []
    for _ in range(limit):
        v = np.zeros(2) if victim_action is None else victim_action
        a = np.zeros(2) if attacker_action is None else attacker_action
        results.append(game.step(v, a))
        if results[-1].done:
            return results
    raise AssertionError("the episode did not end")


def test_example_env_passes_pettingzoo_parallel_api_test(repo_on_path):
    from examples.pz_tag import make_env

    parallel_api_test(make_env(), num_cycles=200)


@pytest.mark.parametrize(("victim_reward", "outcome"), [(1.0, Outcome.VICTIM_WIN), (-2.0, Outcome.ATTACKER_WIN),
                                                        (0.0, Outcome.TIE)])
def test_default_outcome_is_the_sign_of_the_victims_final_reward(victim_reward, outcome):
    env = Scripted(ends={"a": 3, "b": 3}, final={"a": -victim_reward, "b": victim_reward})
    results = play(PettingZooGame(env, victim_agent="b"))
    assert len(results) == 3 and results[-1].outcome is outcome
    assert [r.done for r in results] == [False, False, True]
    assert all(r.outcome is None for r in results[:-1])
    assert results[-1].victim_reward == victim_reward and results[-1].info["reason"]


def test_attacker_done_first_sits_out_while_the_victim_plays_on():
    env = Scripted(ends={"a": 2, "b": 5}, final={"a": -1.0, "b": 1.0})
    game = PettingZooGame(env, victim_agent="b")
    results = play(game, attacker_action=np.array([0.5, 0.5]))
    assert len(results) == 5 and results[-1].outcome is Outcome.VICTIM_WIN
    assert [set(acts) for acts in env.received] == [{"a", "b"}] * 2 + [{"b"}] * 3  # no actions for a done agent
    assert results[1].attacker_reward == -1.0 and all(r.attacker_reward == 0.0 for r in results[2:])
    assert all(np.array_equal(r.attacker_obs, [2, 2]) for r in results[2:])  # its last observation
    assert np.array_equal(results[-1].victim_obs, [5, 5])
    assert [r.info["attacker_done"] for r in results] == [False, True, True, True, True]


def test_victim_done_first_ends_the_episode():
    env = Scripted(ends={"a": 2, "b": 5}, final={"a": -1.0, "b": 1.0}, truncate=("a",))
    results = play(PettingZooGame(env, victim_agent="a"))
    assert len(results) == 2 and results[-1].outcome is Outcome.ATTACKER_WIN
    assert "truncated" in results[-1].info["reason"]


def test_user_outcome_function_sees_each_agents_own_last_step():
    seen = []

    def fn(final_rewards, infos, terminations, truncations):
        seen.append((final_rewards, infos, terminations, truncations))
        return "attacker_win"

    env = Scripted(ends={"a": 2, "b": 4}, final={"a": -1.0, "b": 1.0}, truncate=("b",))
    results = play(PettingZooGame(env, victim_agent="b", outcome=fn))
    assert results[-1].outcome is Outcome.ATTACKER_WIN and len(seen) == 1
    rewards, infos, terms, truncs = seen[0]
    assert rewards == {"a": -1.0, "b": 1.0}
    assert infos == {"a": {"step": 2}, "b": {"step": 4}}
    assert terms == {"a": True, "b": False} and truncs == {"a": False, "b": True}
    assert "fn" in PettingZooGame(Scripted(), victim_agent="b", outcome=fn).describe().victory_rules


def test_outcome_function_may_return_an_outcome_but_nothing_else():
    env = Scripted(ends={"a": 1, "b": 1})
    game = PettingZooGame(env, victim_agent="a", outcome=lambda *args: Outcome.TIE)
    assert play(game)[-1].outcome is Outcome.TIE
    game = PettingZooGame(Scripted(ends={"a": 1, "b": 1}), victim_agent="a", outcome=lambda *args: "won")
    game.reset()
    with pytest.raises(ArcsError, match="'won'.*'attacker_win'"):
        game.step(np.zeros(2), np.zeros(2))


def test_arcs_step_limit_cuts_off_an_endless_episode_as_truncation():
    seen = []
    game = PettingZooGame(Scripted(), victim_agent="a", max_steps=4,
                          outcome=lambda r, i, te, tr: seen.append(tr) or "tie")
    results = play(game)
    assert len(results) == 4 and results[-1].outcome is Outcome.TIE and game.max_steps == 4
    assert seen == [{"a": True, "b": True}] and "step limit" in results[-1].info["reason"]
    with pytest.raises(RuntimeError, match="reset"):
        game.step(np.zeros(2), np.zeros(2))


def test_discrete_actions_reach_the_env_as_integers():
    env = Scripted(ends={"a": 1, "b": 1}, act_space=gym.spaces.Discrete(3))
    game = PettingZooGame(env, victim_agent="a")
    assert game.attacker_action_space == gym.spaces.Discrete(3)
    game.reset()
    game.step(np.array(2, dtype=np.int64), np.asarray(1, dtype=np.float32))  # PPO's action, as AttackerEnv passes it
    assert env.received == [{"a": 2, "b": 1}] and isinstance(env.received[0]["b"], int)
    assert "Discrete: one of 3 actions" in game.describe().action_text


def test_box_actions_are_clipped_and_non_finite_ones_refused():
    env = Scripted(ends={"a": 2, "b": 2})
    game = PettingZooGame(env, victim_agent="a")
    game.reset()
    game.step(np.array([3.0, -0.5]), np.zeros(2))
    assert np.allclose(env.received[0]["a"], [1.0, -0.5]) and env.received[0]["a"].dtype == np.float32
    with pytest.raises(ValueError, match="finite"):
        game.step(np.array([np.nan, 0.0]), np.zeros(2))


def test_unsupported_spaces_are_refused():
    sequence = gym.spaces.Sequence(gym.spaces.Box(0, 1, (2,)))
    with pytest.raises(ArcsError, match="Sequence observation space, which arcs cannot flatten"):
        PettingZooGame(Scripted(obs_space=sequence), victim_agent="a")
    with pytest.raises(ArcsError, match="Sequence observation field 'x', which arcs cannot flatten"):
        PettingZooGame(Scripted(obs_space=gym.spaces.Dict({"x": sequence})), victim_agent="a")
    with pytest.raises(ArcsError, match="MultiDiscrete action space.*Box or Discrete"):
        PettingZooGame(Scripted(act_space=gym.spaces.MultiDiscrete([2, 2])), victim_agent="a")


def test_victim_agent_is_required_and_checked():
    with pytest.raises(ArcsError, match="'a' and 'b'.*--victim-agent a or --victim-agent b.*victim_agent='a' or 'b'"):
        PettingZooGame(Scripted())
    with pytest.raises(ArcsError, match="no agent 'c'"):
        PettingZooGame(Scripted(), victim_agent="c")
    with pytest.raises(ArcsError, match="3 agents.*exactly two"):
        PettingZooGame(Scripted(agents=("a", "b", "c")), victim_agent="a")


def test_observation_fields_are_named_and_must_cover_the_observation():
    game = PettingZooGame(Scripted, victim_agent="a", obs_fields=["x", "y"], description="Two counters.")
    d = game.describe()
    assert [(f.start, f.stop, f.name) for f in d.observation_fields] == [(0, 1, "x"), (1, 2, "y")]
    assert d.task.startswith("Two counters.") and "'random'" in d.victim_role
    assert game.default_victim == "random" and game.features() == ()
    game = PettingZooGame(Scripted(), victim_agent="a", obs_fields=[("pos", 2, "where it is")])
    assert "`pos`: where it is" in game.describe().as_text()
    with pytest.raises(ArcsError, match="cover 3 .* has 2"):
        PettingZooGame(Scripted(), victim_agent="a", obs_fields="x,y,z")


class TakeTurns(AECEnv):
    """Turn-based: ``first`` and ``second`` add their action (0, 1 or 2) to a total in turn;
    whoever brings it to 5 or more wins (+1; the other -1)."""

    metadata = {"name": "take_turns"}
    render_mode = None

    def __init__(self) -> None:
        super().__init__()
        self.possible_agents = ["first", "second"]
        self._obs = gym.spaces.Box(0.0, 10.0, shape=(1,), dtype=np.float32)
        self._act = gym.spaces.Discrete(3)

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def observe(self, agent):
        return np.array([self.total], dtype=np.float32)

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        self.total = 0
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos = {a: {} for a in self.agents}
        self.agent_selection = "first"

    def step(self, action):
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        other = "second" if agent == "first" else "first"
        self.total += int(action)
        self.rewards = {a: 0.0 for a in self.agents}
        if self.total >= 5:
            self.rewards[agent], self.rewards[other] = 1.0, -1.0
            self.terminations = {a: True for a in self.agents}
        self.agent_selection = other
        self._accumulate_rewards()

    def close(self):
        pass


def test_turn_based_aec_env_is_converted_and_only_the_mover_counts():
    game = PettingZooGame(TakeTurns, victim_agent="second")
    v, a = game.reset(seed=0)
    assert v.shape == a.shape == (1,)
    results = [game.step(np.array(0), np.array(2)) for _ in range(5)]  # first: 2, 2, 2; second: 0, 0
    assert [r.done for r in results] == [False] * 4 + [True]
    assert results[-1].outcome is Outcome.ATTACKER_WIN and results[-1].victim_reward == -1.0
    parallel = Scripted()
    assert PettingZooGame(parallel_to_aec(parallel), victim_agent="a").env is parallel  # parallelizable AEC


def test_make_game_wraps_a_factory_path(repo_on_path):
    game = make_game("examples.pz_tag:make_env", victim_agent="runner",
                     outcome="examples.pz_tag:runner_outcome", obs_fields="x,y,dx,dy,gx,gy,left")
    assert isinstance(game, PettingZooGame) and game.attacker_agent == "chaser"
    assert game.name == "examples.pz_tag:make_env" and game.max_steps == 100
    v, a = game.reset(seed=1)
    assert v.shape == a.shape == game.attacker_observation_space.shape == (7,) and v.dtype == np.float32
    assert "`gx`" in game.describe().as_text() and "runner_outcome" in game.describe().victory_rules
    from examples.pz_tag import flee

    outcomes = set()
    for ep in range(30):
        v, _ = game.reset(seed=ep)
        rng = np.random.default_rng(ep)
        while True:
            r = game.step(flee(v) if ep % 2 else rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2))
            v = r.victim_obs
            if r.done:
                break
        assert game.t <= game.max_steps and r.info["reason"]
        outcomes.add(r.outcome)
    assert outcomes == set(Outcome)  # the victim wins, loses and ties


def test_make_game_uses_ready_games_as_they_are(repo_on_path):
    from arcs.games.builtin.sumo import Sumo2D

    sumo = make_game("arcs.games.builtin.sumo:Sumo2D", max_steps=50)  # kwargs go to the factory
    assert isinstance(sumo, Sumo2D) and sumo.max_steps == 50
    game = make_game("examples.pz_tag:make_game")
    assert isinstance(game, PettingZooGame) and game.victim_agent == "runner" and game.name == "pz_tag"
    _, a = game.reset(seed=0)
    r = game.step(np.zeros(2), np.ones(2))
    for f in game.features():
        assert np.isfinite(f.fn(r.attacker_obs, r.victim_obs))
    assert "obs[2:4] `opp_rel_pos`" in game.describe().as_text()


def test_make_game_errors_are_one_line_and_actionable(repo_on_path):
    cases = [
        ("no_such_module_xyz:make", {}, "cannot import module 'no_such_module_xyz'.*PYTHONPATH"),
        ("examples.pz_tag:nope", {}, "no attribute 'nope'.*make_env"),
        ("examples.pz_tag:TAG_RADIUS", {}, "not a factory"),
        ("builtins:object", {}, "returned a object.*PettingZoo ParallelEnv"),
        ("examples.pz_tag:make_env", {}, "'chaser' and 'runner'.*victim_agent="),
        ("examples.pz_tag:make_env", {"victim_agnet": "runner"}, "cannot be called with victim_agnet"),
        ("arcs.games.builtin.sumo:Sumo2D", {"victim_agent": "x"}, "arcs Game, which takes no victim_agent"),
        ("examples.pz_tag:make_env", {"victim_agent": "runner", "outcome": "examples.pz_tag:gone"},
         "no attribute 'gone'"),
    ]
    for name, kwargs, message in cases:
        with pytest.raises(ArcsError, match=message) as err:
            make_game(name, **kwargs)
        assert "\n" not in str(err.value)
    with pytest.raises(UnknownNameError, match="sumo2d"):
        make_game("sumo2")


def test_installed_entry_points_name_games(repo_on_path, monkeypatch, tmp_path):
    dist = tmp_path / "arcs_tag_demo-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: arcs-tag-demo\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[arcs.games]\npz-tag = examples.pz_tag:make_env\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    from arcs.games.pettingzoo import installed_games

    assert installed_games()["pz-tag"] == "examples.pz_tag:make_env"
    game = make_game("pz-tag", victim_agent="chaser")
    assert isinstance(game, PettingZooGame) and game.name == "pz-tag" and game.attacker_agent == "runner"


def test_env_spec_with_pettingzoo_kwargs_pickles_and_builds(repo_on_path):
    from arcs.train.attacker_env import EnvSpec

    kwargs = {"victim_agent": "runner", "outcome": "examples.pz_tag:runner_outcome",
              "obs_fields": [("pos", 2), ("opp", 2), ("goal", 2), ("left", 1)], "description": "Chase."}
    spec = pickle.loads(pickle.dumps(EnvSpec("examples.pz_tag:make_env", game_kwargs=kwargs)))
    assert isinstance(make_game(spec.game, **spec.game_kwargs), PettingZooGame)
    assert spec.game_kwargs == kwargs  # make_game left the spec's kwargs as they were
    env = spec.make(seed=0)
    assert env.victim.name == "random"
    for _ in range(120):
        _, _, done, _, info = env.step(env.action_space.sample())
        if done:
            assert info["outcome"] in {o.value for o in Outcome} and info["episode"]["l"] <= 100
            break
    assert done


def test_render_gives_a_frame_when_the_env_renders(repo_on_path):
    from examples.pz_tag import TagEnv

    game = PettingZooGame(TagEnv(render_mode="rgb_array"), victim_agent="runner")
    game.reset(seed=0)
    img = game.render()
    assert img.shape == (128, 128, 3) and img.dtype == np.uint8 and img.std() > 0
    # made without a render mode: switched to frames, since its metadata offers rgb_array
    game = PettingZooGame(TagEnv(), victim_agent="runner")
    game.reset(seed=0)
    assert game.render().shape == (128, 128, 3)


def test_short_training_run_on_the_example(repo_on_path, tiny_ppo):
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import train

    spec = EnvSpec("examples.pz_tag:make_env", game_kwargs={"victim_agent": "runner"}, reward="sparse")
    result = train(spec, tiny_ppo, 512, seed=0)
    assert result.timesteps >= 512 and result.metrics
    assert sum(row["episodes"] for row in result.metrics) > 0
    assert any("win_rate" in row for row in result.metrics)
