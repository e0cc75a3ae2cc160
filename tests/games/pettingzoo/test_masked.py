"""Turn-based PettingZoo games with legal-move masks (classic Connect Four, tic-tac-toe): the layout,
outcomes, legal-only players, the minimax victims and the MaskablePPO attacker."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("sb3_contrib")

from pettingzoo import ParallelEnv  # noqa: E402

from arcs.errors import ArcsError  # noqa: E402
from arcs.games import Outcome, make_game  # noqa: E402
from arcs.games.masks import legal, mask_size  # noqa: E402
from arcs.games.pettingzoo import PettingZooGame  # noqa: E402
from arcs.train.attacker_env import EnvSpec  # noqa: E402
from arcs.victims import load_victim  # noqa: E402

C4 = "pettingzoo.classic.connect_four_v3:env"
TTT = "pettingzoo.classic.tictactoe_v3:env"


def c4(victim_agent: str = "player_1") -> PettingZooGame:
    return make_game(C4, victim_agent=victim_agent)


def play(game, victim, attacker, seed: int):
    """One game of ``victim`` against ``attacker`` (both victims by interface); its last step result and
    every (seat, observation, move) played on a turn."""
    vo, ao = game.reset(seed=seed)
    victim.reset(seed=seed)
    attacker.reset(seed=seed + 1)
    moves = []
    while True:
        va, aa = victim.act(vo), attacker.act(ao)
        moves += [("victim", vo, int(va)), ("attacker", ao, int(aa))]
        res = game.step(va, aa)
        vo, ao = res.victim_obs, res.attacker_obs
        if res.done:
            return res, moves


def test_connect_four_lays_out_board_then_mask_and_describes_both():
    game = c4()
    assert game.attacker_observation_space.shape == (6 * 7 * 2 + 7,)
    assert mask_size(game) == mask_size(game, "victim") == 7
    text = game.describe().as_text()
    assert "obs[0:84] `observation`" in text and "obs[84:91] `action_mask`" in text
    assert "turn-based" in text and "illegal move" in text
    vo, ao = game.reset(seed=0)
    assert ao[-7:].tolist() == [1] * 7 and vo[-7:].tolist() == [0] * 7  # player_0 moves first
    res = game.step(np.asarray(0), np.asarray(3))
    assert res.attacker_obs[-7:].sum() == 0 and res.victim_obs[-7:].sum() == 7
    assert res.victim_obs[:84].reshape(6, 7, 2)[5, 3, 1] == 1  # the attacker's stone, from the victim's side


def test_off_turn_masks_allow_only_the_ignored_move_zero():
    assert legal(np.zeros(10), 7).tolist() == [True] + [False] * 6
    row = np.r_[np.zeros(3), [0, 1, 0, 1, 0, 0, 1]]
    assert legal(np.stack([row, np.zeros(10)]), 7).tolist() == [
        [False, True, False, True, False, False, True], [True] + [False] * 6]


class DictEnv(ParallelEnv):
    """Two agents observing a Dict without a mask; done after one step."""

    metadata = {"name": "dict_env"}
    possible_agents = ["a", "b"]

    def __init__(self) -> None:
        self.agents: list[str] = []
        self._space = gym.spaces.Dict({"pos": gym.spaces.Box(-1, 1, (2,)), "id": gym.spaces.Discrete(3)})

    def observation_space(self, agent):
        return self._space

    def action_space(self, agent):
        return gym.spaces.Discrete(2)

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        return {a: {"pos": np.array([0.5, -0.5], np.float32), "id": 2} for a in self.agents}, {}

    def step(self, actions):
        obs = {a: {"pos": np.zeros(2, np.float32), "id": 0} for a in self.agents}
        self.agents = []
        return obs, {"a": 1.0, "b": -1.0}, {"a": True, "b": True}, {"a": False, "b": False}, {}


def test_other_dicts_are_flattened_field_by_field_with_their_names():
    game = PettingZooGame(DictEnv(), victim_agent="a")
    assert mask_size(game) == 0 and game.attacker_observation_space.shape == (5,)  # Dict keys sorted: id, pos
    _, ao = game.reset(seed=0)
    assert ao.tolist() == [0, 0, 1, 0.5, -0.5]  # id 2 one-hot, then pos
    assert "obs[0:3] `id`" in game.describe().as_text() and "obs[3:5] `pos`" in game.describe().as_text()


def test_a_mask_must_match_a_discrete_action_space():
    from arcs.games.pettingzoo.spaces import observation_layout

    space = gym.spaces.Dict({"observation": gym.spaces.Box(0, 1, (4,)), "action_mask": gym.spaces.MultiBinary(3)})
    with pytest.raises(ArcsError, match="action_mask of 3 entries.*Discrete"):
        observation_layout("p", space, gym.spaces.Discrete(4))
    assert observation_layout("p", space, gym.spaces.Discrete(3))[1].mask == 3


@pytest.mark.parametrize(("illegal_seat", "outcome"), [("attacker", Outcome.VICTIM_WIN), ("victim", Outcome.ATTACKER_WIN)])
def test_an_illegal_move_loses_the_game_for_whoever_made_it(illegal_seat, outcome):
    game = c4(victim_agent="player_0" if illegal_seat == "victim" else "player_1")  # player_0 moves first
    game.reset(seed=0)
    results = [game.step(np.asarray(0), np.asarray(0)) for _ in range(7)]  # both fill column 0, then a 7th
    res = results[-1]
    assert not any(r.done for r in results[:-1])
    assert res.done and res.outcome is outcome
    assert f"illegal move by the {illegal_seat}" in res.info["reason"]


def test_a_win_a_loss_and_the_rules_default_outcome():
    game = c4()
    game.reset(seed=0)
    res = None
    for _ in range(7):  # the attacker (first to move) stacks column 3, the victim column 0: four first
        res = game.step(np.asarray(0), np.asarray(3))
        if res.done:
            break
    assert res is not None and res.outcome is Outcome.ATTACKER_WIN and res.attacker_reward == 1.0


def test_zero_random_and_the_references_play_legal_moves_only():
    from arcs.evaluation.references import reference_policy

    game = c4()
    spec = EnvSpec(C4, game_kwargs={"victim_agent": "player_1"})
    zero = reference_policy("zero", spec)
    rand = reference_policy("random", spec, seed=3)
    full = np.r_[np.zeros(84), [0, 1, 1, 0, 1, 1, 0]]
    assert zero(full[None]).tolist() == [1]
    assert set(np.concatenate([rand(full[None]) for _ in range(40)]).tolist()) == {1, 2, 4, 5}
    for seed in range(20):
        res, moves = play(game, load_victim("random", game, seed=seed), load_victim("zero", game), seed)
        assert "illegal" not in res.info["reason"]
        assert all(legal(o, 7)[m] for _, o, m in moves)


def test_minimax_beats_random_play_from_either_seat():
    for seat in ("player_0", "player_1"):
        game = c4(victim_agent=seat)
        minimax = load_victim("minimax", game)
        outcomes = [play(game, minimax, load_victim("random", game), s)[0].outcome for s in range(25)]
        assert outcomes.count(Outcome.VICTIM_WIN) >= 24


def test_minimax_takes_a_win_and_blocks_a_loss():
    from arcs.victims.boards import connect_four_values

    game = c4(victim_agent="player_0")  # the victim moves first
    victim = load_victim("minimax:2", game)
    vo, ao = game.reset(seed=0)
    for va, aa in ((3, 0), (3, 0), (3, 6)):
        game.step(np.asarray(va), np.asarray(0))
        res = game.step(np.asarray(0), np.asarray(aa))
        vo = res.victim_obs
    assert int(victim.act(vo)) == 3  # three of its own in column 3: it plays the fourth
    opp = 0b111  # the opponent's three stones in column 0 (a column is 7 bits, the bottom first)
    cur = (1 << 42) | (1 << 43) | (1 << 28)  # the mover's two in column 6 and one in column 4: no threat
    values = dict(connect_four_values(cur, cur | opp, 2))
    assert max(values, key=values.__getitem__) == 0 and all(v < values[0] for c, v in values.items() if c)  # blocks


def test_tictactoe_minimax_never_loses():
    for seat in ("player_1", "player_2"):
        game = make_game(TTT, victim_agent=seat)
        minimax = load_victim("minimax", game)
        outcomes = [play(game, minimax, load_victim("random", game), s)[0].outcome for s in range(20)]
        assert Outcome.ATTACKER_WIN not in outcomes and outcomes.count(Outcome.VICTIM_WIN) >= 12


def test_minimax_refuses_other_games_and_bad_depths():
    with pytest.raises(ArcsError, match="the minimax victim plays connect four"):
        load_victim("minimax", make_game("sumo2d"))
    with pytest.raises(ArcsError, match="whole number"):
        load_victim("minimax:deep", c4())
    with pytest.raises(ArcsError, match="1 to 8"):
        load_victim("minimax:12", c4())


def test_the_attacker_trains_with_maskable_ppo_and_only_ever_plays_legal_moves(tiny_ppo, tmp_path):
    from sb3_contrib import MaskablePPO

    from arcs.attackers import resolve_attacker
    from arcs.runs.folder import RunFolder
    from arcs.train.ppo import load_attacker, save_attacker, train

    spec = EnvSpec(C4, game_kwargs={"victim_agent": "player_1"}, reward="sparse")
    run = RunFolder.create(tmp_path / "run", {})
    result = train(spec, tiny_ppo, 256, seed=0, run=run, checkpoint_every=128)
    assert isinstance(result.model, MaskablePPO) and result.model.mask_size == 7
    buf = result.model.rollout_buffer  # the last rollout, collected in numpy: actions drawn among legal moves
    taken = buf.action_masks.reshape(-1, 7)[np.arange(buf.actions.size), buf.actions.reshape(-1).astype(int)]
    assert taken.all() and (buf.action_masks.sum(-1) < 7).any()
    resumed = train(spec, tiny_ppo, 512, seed=0, run=run, resume=True, checkpoint_every=128)
    assert isinstance(resumed.model, MaskablePPO) and resumed.resumed_from >= 256
    model_path, norm_path = save_attacker(resumed, tmp_path)
    model, _ = load_attacker(model_path, norm_path)
    assert isinstance(model, MaskablePPO)
    game = c4()
    attacker = resolve_attacker(model_path, game, deterministic=False, seed=0)
    for seed in range(10):
        vo, ao = game.reset(seed=seed)
        victim = load_victim("random", game, seed=seed)
        while True:
            move = int(np.asarray(attacker.single(ao)).reshape(-1)[0])
            assert legal(ao, 7)[move]
            res = game.step(victim.act(vo), np.asarray(move))
            vo, ao = res.victim_obs, res.attacker_obs
            if res.done:
                assert "illegal" not in res.info["reason"]
                break


def test_maskable_ppo_zips_are_victims_that_play_legal_moves(tiny_ppo, tmp_path):
    """An arcs-trained attacker (board + mask) and a MaskablePPO that saw the board alone (its masks from an
    ActionMasker) both load as ``sb3:`` victims of the other seat and never play an illegal move."""
    from sb3_contrib import MaskablePPO

    from arcs.train.ppo import save_attacker, train

    spec = EnvSpec(C4, game_kwargs={"victim_agent": "player_1"}, reward="sparse")
    model_path, _ = save_attacker(train(spec, tiny_ppo, 128, seed=0), tmp_path)
    board_only = MaskablePPO("MlpPolicy", _BoardEnv(), n_steps=32, batch_size=32, seed=0, device="cpu")
    (tmp_path / "own").mkdir()
    board_only.save(tmp_path / "own" / "board_only.zip")  # a folder of its own: no vecnormalize.pkl beside it
    game = c4(victim_agent="player_0")  # the victim seat is the one the attacker trained in
    for spec_ in (f"sb3:{model_path}", f"sb3:{tmp_path / 'own' / 'board_only.zip'}"):
        victim = load_victim(spec_, game, stochastic=True, seed=0)
        for seed in range(6):
            res, moves = play(game, victim, load_victim("random", game, seed=seed), seed)
            assert "illegal" not in res.info["reason"]
            assert all(legal(o, 7)[m] for who, o, m in moves if who == "victim")


class _BoardEnv(gym.Env):
    """A stand-in with Connect Four's board space and masks (for building a board-only MaskablePPO)."""

    observation_space = gym.spaces.Box(0, 1, (6, 7, 2), dtype=np.int8)
    action_space = gym.spaces.Discrete(7)

    def reset(self, *, seed=None, options=None):
        return np.zeros((6, 7, 2), np.int8), {}

    def step(self, action):
        return np.zeros((6, 7, 2), np.int8), 0.0, True, False, {}

    def action_masks(self):
        return np.ones(7, dtype=bool)


@pytest.mark.slow
def test_the_reward_search_and_critical_states_run_on_a_board_game(tmp_path, monkeypatch):
    """ARCS end to end on Connect Four: the offline generator writes rewards from the board's features, the
    search validates them on the game made with its victim_agent, and the mask perturbs with legal moves."""
    from arcs.commands import main

    monkeypatch.setenv("ARCS_CACHE_DIR", str(tmp_path / "cache"))
    tiny = ["--steps", "512", "--seed", "0", "--eval-episodes", "2", "--n-envs", "2", "--n-steps", "128",
            "--batch-size", "64", "--vec-env", "dummy"]
    cs = ["--set", "mask_updates=2", "--set", "mask_min_updates=1", "--set", "mask_refit_updates=1",
          "--set", "mask_n_steps=64", "--set", "warm_start_epochs=1", "--set", "warm_start_transitions=256",
          "--set", "validation_episodes=2", "--set", "validation_doses=false", "--set", "finetune_steps=256",
          "--set", "gate_margin=null", "--set", "rounds=1", "--set", "candidates=1", "--set", "search_steps=256",
          "--set", "workers=1"]
    run = tmp_path / "c4"
    assert main(["attack", "--game", C4, "--victim-agent", "player_1", "--victim", "minimax", "--method", "arcs",
                 "--out", str(run), *tiny, *cs]) == 0
    code = next((run / "search").rglob("reward.py")).read_text()
    assert "open_threes" in code or "centre_control" in code  # composed from the board's own features
    assert not list(run.rglob("error.txt"))


def test_a_known_board_has_its_rules_step_limit_and_a_given_limit_reaches_the_adapter():
    assert c4().max_steps == 42 and make_game(TTT, victim_agent="player_1").max_steps == 9
    assert c4().critical_defaults.c1 <= 4  # the perturbed-step bounds scale with a 42-turn game, not 1000
    assert make_game(C4, victim_agent="player_1", max_steps=30).max_steps == 30  # the env refuses it: arcs keeps it


def test_a_python_victim_reads_the_mask_from_its_observation(tmp_path):
    (tmp_path / "lowest.py").write_text(
        "import numpy as np\n"
        "def act(obs):\n"
        "    legal = np.flatnonzero(obs[-7:] > 0.5)\n"
        "    return int(legal[0]) if len(legal) else 0\n")
    game = c4(victim_agent="player_0")  # it moves first; both seats play the lowest legal column
    victim = load_victim(f"py:{tmp_path / 'lowest.py'}:act", game)
    res, moves = play(game, victim, load_victim("zero", game), 0)
    assert "illegal" not in res.info["reason"]
    # column 0 fills with alternating stones after 3 moves each; the mask then moves the victim to column 1
    assert [m for who, o, m in moves if who == "victim" and o[-7:].any()][:4] == [0, 0, 0, 1]


@pytest.mark.slow
def test_sharded_masked_training_collects_the_same_rollouts_as_one_process(tiny_ppo):
    """The masks travel with the policy snapshot to the shards: two shards give the same training, bit for
    bit, as one process (every env samples from its own stream)."""
    import dataclasses

    from arcs.train.ppo import train

    spec = EnvSpec(C4, game_kwargs={"victim_agent": "player_1"}, reward="sparse")
    one = train(spec, dataclasses.replace(tiny_ppo, vec_env="dummy"), 256, seed=3)
    two = train(spec, dataclasses.replace(tiny_ppo, vec_env="shards", shards=2), 256, seed=3)
    for a, b in zip(one.model.policy.parameters(), two.model.policy.parameters(), strict=True):
        assert np.array_equal(a.detach().numpy(), b.detach().numpy())
    assert np.array_equal(one.model.rollout_buffer.action_masks, two.model.rollout_buffer.action_masks)


def test_the_critical_state_perturbation_replaces_the_victims_move_by_a_random_legal_one():
    from arcs.critical.perturbation import Arena, play

    arena = Arena(EnvSpec(C4, victim="minimax", game_kwargs={"victim_agent": "player_1"}))
    game, step, seen = arena.game, arena.game.step, []

    def watched(victim_action, attacker_action):
        vo = game._last_obs[game.victim_agent]
        if vo[-7:].any():
            seen.append(bool(legal(vo, 7)[int(victim_action)]))
        res = step(victim_action, attacker_action)
        assert "illegal" not in res.info.get("reason", "")
        return res

    game.step = watched
    zero = lambda obs: np.asarray(int(np.argmax(legal(obs, 7))))  # noqa: E731
    episodes = [play(arena, zero, lambda t, o, rng: True, seed) for seed in range(10)]
    assert all(seen) and len(seen) > 30 and sum(e.perturbed for e in episodes) >= len(seen)
