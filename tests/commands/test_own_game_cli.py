"""The CLI on PettingZoo games written outside the project (Discrete and Box actions, agents done at
different times, a turn-based AEC env, a user outcome, a stateful victim class), and ``arcs eval``,
``arcs record``, ``arcs show`` and ``--set`` on the run folders every kind of method writes."""

from __future__ import annotations

import textwrap

import pytest

pytest.importorskip("pettingzoo")

GAMES = '''
import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import AgentSelector

OBS3, ACT3 = spaces.Box(-1, 1, shape=(3,), dtype=np.float32), spaces.Discrete(3)
OBS_RACE, ACT_RACE = spaces.Box(-5, 5, shape=(2,), dtype=np.float32), spaces.Box(-1, 1, shape=(1,), dtype=np.float32)
OBS_TURNS, ACT_TURNS = spaces.Box(0, 10, shape=(2,), dtype=np.float32), spaces.Discrete(2)


class Duel(ParallelEnv):
    """Discrete actions, no render mode: 0 rest, 1 block, 2 strike (hits unless the other blocks)."""
    metadata = {"name": "duel_v0"}

    def __init__(self, max_cycles=20):
        self.possible_agents, self.agents, self.max_cycles = ["red", "blue"], [], max_cycles

    def observation_space(self, agent):
        return OBS3

    def action_space(self, agent):
        return ACT3

    def reset(self, seed=None, options=None):
        self.agents, self.t, self.hp = list(self.possible_agents), 0, {"red": 2, "blue": 2}
        return {a: self._obs(a) for a in self.agents}, {a: {} for a in self.agents}

    def _obs(self, a):
        o = "blue" if a == "red" else "red"
        return np.array([self.hp[a] / 2, self.hp[o] / 2, self.t / self.max_cycles], dtype=np.float32)

    def step(self, actions):
        self.t += 1
        for a, act in actions.items():
            o = "blue" if a == "red" else "red"
            if int(act) == 2 and int(actions[o]) != 1:
                self.hp[o] -= 1
        rew = {a: 0.0 for a in self.agents}
        dead = [a for a in self.agents if self.hp[a] <= 0]
        if len(dead) == 1:
            rew = {a: (-1.0 if a in dead else 1.0) for a in self.agents}
        term = {a: bool(dead) for a in self.agents}
        trunc = {a: self.t >= self.max_cycles for a in self.agents}
        obs = {a: self._obs(a) for a in self.agents}
        infos = {a: {"hp": self.hp[a]} for a in self.agents}
        if dead or self.t >= self.max_cycles:
            self.agents = []
        return obs, rew, term, trunc, infos


class Race(ParallelEnv):
    """Box actions; each agent is done when it reaches x = 1, so they finish at different times."""
    metadata = {"name": "race_v0"}

    def __init__(self):
        self.possible_agents, self.agents = ["runner", "blocker"], []

    def observation_space(self, agent):
        return OBS_RACE

    def action_space(self, agent):
        return ACT_RACE

    def reset(self, seed=None, options=None):
        self.agents, self.t = list(self.possible_agents), 0
        self.x = {a: 0.0 for a in self.agents}
        return {a: np.array([0, 0], np.float32) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        self.t += 1
        out = {}, {}, {}, {}, {}
        for a in self.agents:
            self.x[a] += 0.2 * float(np.clip(actions[a][0], -1, 1))
            out[0][a] = np.array([self.x[a], self.t / 30], np.float32)
            out[1][a] = 1.0 if self.x[a] >= 1 else 0.0
            out[2][a], out[3][a], out[4][a] = self.x[a] >= 1, self.t >= 30, {}
        self.agents = [a for a in self.agents if not (out[2][a] or out[3][a])]
        return out


class Turns(AECEnv):
    """Turn-based: three turns each of 0 or 1; more ones wins."""
    metadata = {"name": "turns_v0", "is_parallelizable": True}

    def __init__(self):
        super().__init__()
        self.possible_agents = ["p0", "p1"]

    def observation_space(self, agent):
        return OBS_TURNS

    def action_space(self, agent):
        return ACT_TURNS

    def observe(self, agent):
        o = "p1" if agent == "p0" else "p0"
        return np.array([self.score[agent], self.score[o]], np.float32)

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        self.score = {a: 0 for a in self.agents}
        self.rewards = {a: 0 for a in self.agents}
        self._cumulative_rewards = {a: 0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos = {a: {} for a in self.agents}
        self._sel = AgentSelector(self.agents)
        self.agent_selection, self.turns = self._sel.next(), 0

    def step(self, action):
        if self.terminations[self.agent_selection] or self.truncations[self.agent_selection]:
            self._was_dead_step(action)
            return
        a = self.agent_selection
        self._cumulative_rewards[a] = 0
        self.score[a] += int(action)
        self.turns += 1
        self.rewards = {x: 0 for x in self.agents}
        if self.turns >= 6:
            r0 = float(np.sign(self.score["p0"] - self.score["p1"]))
            self.rewards = {"p0": r0, "p1": -r0}
            self.terminations = {x: True for x in self.agents}
        self.agent_selection = self._sel.next()
        self._accumulate_rewards()


def make_duel():
    return Duel()


def make_race():
    return Race()


def make_turns():
    return Turns()


def blue_hurt(final_rewards, infos, terminations, truncations):
    """The attacker wins when it took any of the victim's hit points, else the victim wins."""
    return "attacker_win" if infos["blue"].get("hp", 2) < 2 else "victim_win"
'''

POLICIES = '''
import numpy as np


class Alternate:
    """Strike, then block, then strike...: a stateful victim (reset at every episode)."""
    resets = 0

    def __init__(self):
        self.n = 0

    def reset(self):
        self.n = 0
        type(self).resets += 1

    def __call__(self, obs):
        self.n += 1
        return 2 if self.n % 2 else 1


def forward(obs):
    return np.array([1.0], np.float32)


def first(obs):
    return 1
'''

TINY = ["--steps", "512", "--seed", "0", "--eval-episodes", "6", "--n-envs", "2", "--n-steps", "128",
        "--batch-size", "64", "--vec-env", "dummy"]


@pytest.fixture
def own(tmp_path, monkeypatch):
    pkg = tmp_path / "outside" / "mypkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "games.py").write_text(textwrap.dedent(GAMES))
    (pkg / "policies.py").write_text(textwrap.dedent(POLICIES))
    monkeypatch.syspath_prepend(str(tmp_path / "outside"))
    monkeypatch.setenv("ARCS_CACHE_DIR", str(tmp_path / "cache"))
    _forget_mypkg()  # another test's mypkg (same name, other files) must not shadow this one
    yield tmp_path
    _forget_mypkg()


def _forget_mypkg():
    import importlib
    import sys

    for name in [m for m in sys.modules if m == "mypkg" or m.startswith("mypkg.")]:
        del sys.modules[name]
    importlib.invalidate_caches()


def test_the_outside_games_pass_pettingzoo_api_tests(own):
    from mypkg import games
    from pettingzoo.test import api_test, parallel_api_test

    parallel_api_test(games.make_duel(), num_cycles=30)
    parallel_api_test(games.make_race(), num_cycles=30)
    api_test(games.make_turns(), num_cycles=10)


@pytest.mark.slow
def test_discrete_game_stateful_victim_eval_record_show(own, capsys):
    from mypkg.policies import Alternate

    from arcs.commands import main

    run = own / "duel"
    assert main(["attack", "--game", "mypkg.games:make_duel", "--victim-agent", "blue",
                 "--victim", "py:mypkg.policies:Alternate", "--method", "baseline1", "--out", str(run),
                 *TINY]) == 0
    assert "success against py:mypkg.policies:Alternate" in capsys.readouterr().out
    assert Alternate.resets > 6  # reset at every episode
    assert main(["eval", "--run", str(run), "--episodes", "4", "--references", "zero"]) == 0
    assert "attacker" in capsys.readouterr().out
    # the env renders nothing: arcs draws a state view, with the colour key in the caption
    gif = own / "duel.gif"
    assert main(["record", "--run", str(run), "--out", str(gif), "--max-steps", "5"]) == 0
    import imageio.v2 as imageio

    frames = imageio.mimread(gif)
    assert len(frames) >= 2 and frames[0].shape[1] >= 300
    assert main(["show", str(run)]) == 0
    assert "victim_agent: blue" in capsys.readouterr().out


def test_state_view_and_legend_of_a_game_without_frames(own):
    import numpy as np

    from arcs.games import make_game

    g = make_game("mypkg.games:make_duel", victim_agent="blue")
    assert g.render() is None  # nothing to draw before reset
    g.reset(seed=0)
    g.step(np.array(2), np.array(0))
    frame = g.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    red = (frame[..., 0] > 150) & (frame[..., 2] < 100)
    blue = (frame[..., 2] > 150) & (frame[..., 0] < 100)
    assert red.any() and blue.any()
    assert g.render_legend == "red: attacker (red)   blue: victim (blue)"


@pytest.mark.slow
def test_box_game_agents_done_at_different_times_and_aec_game(own, capsys):
    from arcs.commands import main

    assert main(["attack", "--game", "mypkg.games:make_race", "--victim-agent", "runner",
                 "--victim", "py:mypkg.policies:forward", "--out", str(own / "race"), *TINY]) == 0
    out = capsys.readouterr().out
    assert "│ attacker │" in out and "success against py:mypkg.policies:forward" in out
    assert main(["record", "--run", str(own / "race"), "--out", str(own / "race.gif")]) == 0
    assert "episode 0: victim_win" in capsys.readouterr().out  # the runner is done first; it won
    assert main(["attack", "--game", "mypkg.games:make_turns", "--victim-agent", "p0", "--victim", "random",
                 "--out", str(own / "turns"), *TINY]) == 0
    assert main(["eval", "--run", str(own / "turns"), "--episodes", "4"]) == 0


def test_user_outcome_function_from_the_command_line(own, capsys):
    from arcs.commands import main

    common = ["eval", "--game", "mypkg.games:make_duel", "--victim-agent", "blue", "--victim",
              "py:mypkg.policies:first", "--episodes", "4", "--references", ""]
    # the victim always blocks: by reward sign every episode ties, by blue_hurt the victim wins
    assert main([*common, "--attacker", "zero"]) == 0
    assert "│ attacker │ 0.000" in capsys.readouterr().out
    assert main([*common, "--attacker", "zero", "--outcome", "mypkg.games:blue_hurt", "--json",
                 str(own / "e.json")]) == 0
    import json

    res = json.loads((own / "e.json").read_text())["results"]["attacker"]
    assert res["victim_wins"] == 4 and res["ties"] == 0


def test_games_command_takes_the_game_flags(own, capsys):
    from arcs.commands import main

    assert main(["games", "mypkg.games:make_duel"]) == 2
    err = capsys.readouterr().err
    assert "--victim-agent red or --victim-agent blue" in err
    assert main(["games", "mypkg.games:make_duel", "--victim-agent", "blue", "--obs-fields", "own_hp,opp_hp,time",
                 "--game-description", "A duel of strikes and blocks."]) == 0
    out = capsys.readouterr().out
    assert "A duel of strikes and blocks." in out and "`opp_hp`" in out and "Discrete" in out
    (own / "about.txt").write_text("Read from a file.\n")
    assert main(["games", "mypkg.games:make_duel", "--victim-agent", "blue", "--obs-fields", "hp:2,time",
                 "--game-description", f"@{own / 'about.txt'}"]) == 0
    out = capsys.readouterr().out
    assert "Read from a file." in out and "`hp`" in out
    assert main(["games", "mypkg.games:make_duel", "--victim-agent", "blue", "--obs-fields", "hp:x"]) == 2
    assert "NAME:WIDTH" in capsys.readouterr().err


def test_a_victim_for_other_spaces_is_refused_naming_both(own, capsys):
    from arcs.commands import main

    assert main(["eval", "--game", "mypkg.games:make_duel", "--victim-agent", "blue", "--victim",
                 "builtin:sumo2d", "--episodes", "2"]) == 2
    err = capsys.readouterr().err
    assert "Box(-inf, inf, (20,), float32)" in err and "Box(-1.0, 1.0, (3,), float32)" in err
    assert "Discrete(3)" in err and "Box(-1.0, 1.0, (2,), float32)" in err


def test_set_names_close_matches_and_refuses_other_methods_settings(tmp_path, capsys):
    from arcs.commands import main

    out = ["--out", str(tmp_path / "r"), "--game", "sumo2d", "--steps", "64"]
    assert main(["attack", "--method", "arcs", "--set", "critical.c3=12", *out]) == 2
    err = capsys.readouterr().err
    assert "critical.c1" in err and "critical.c2" in err and "\n" not in err.strip()
    assert main(["attack", "--method", "baseline1", "--set", "critical.c1=12", *out]) == 2
    err = capsys.readouterr().err
    assert "method baseline1 has no setting c1" in err and "baseline1cs" in err
    assert main(["attack", "--method", "ar", "--set", "search.round=1", *out]) == 2
    assert "search.rounds" in capsys.readouterr().err
    assert main(["attack", "--set", "method=ar", "--set", "rounds=0", *out]) == 2  # the method from --set
    err = capsys.readouterr().err
    assert "no such setting" not in err and "rounds" in err and "at least 1" in err


# ------------------------------------------------------------------ run folders of every method
CS = ["--set", "mask_updates=2", "--set", "mask_min_updates=1", "--set", "mask_refit_updates=1",
      "--set", "mask_n_steps=64", "--set", "warm_start_epochs=1", "--set", "warm_start_transitions=256",
      "--set", "validation_episodes=2", "--set", "validation_doses=false", "--set", "finetune_steps=256",
      "--set", "gate_margin=null"]
SEARCH = ["--set", "rounds=1", "--set", "candidates=1", "--set", "search_steps=256", "--set", "workers=1"]
BUILTIN = ["--game", "sumo2d", "--steps", "512", "--seed", "0", "--eval-episodes", "2", "--n-envs", "2",
           "--n-steps", "128", "--batch-size", "64", "--vec-env", "dummy"]


@pytest.mark.slow
@pytest.mark.parametrize("method", ["baseline2", "baseline1cs", "ar", "arcs"])
def test_eval_record_and_show_work_on_every_folder_a_method_writes(method, tmp_path, monkeypatch, capsys):
    from arcs.commands import main

    monkeypatch.setenv("ARCS_CACHE_DIR", str(tmp_path / "cache"))
    run = tmp_path / method
    extra = (CS if method.endswith("cs") or method == "arcs" else []) + (SEARCH if method in ("ar", "arcs") else [])
    assert main(["attack", "--method", method, "--out", str(run), *BUILTIN, *extra]) == 0
    capsys.readouterr()
    cs = method.endswith("cs") or method == "arcs"
    folders = [run] + ([run / "pre", run / "plain", run / "cs"] if cs else [])
    if method in ("ar", "arcs"):
        folders.append(next((run / "search").glob("round_*/candidate_*")))  # a candidate's attacker
    for f in folders:
        assert main(["eval", "--run", str(f), "--episodes", "2", "--references", ""]) == 0, f
        assert main(["show", str(f)]) == 0, f
    assert main(["record", "--run", str(run), "--out", str(tmp_path / "v.gif"), "--max-steps", "3"]) == 0
    if cs:
        for phase in ("pre", "plain", "cs"):
            assert main(["eval", "--run", str(run), "--phase", phase, "--episodes", "2", "--references", ""]) == 0
        assert main(["eval", "--run", str(run / "cs"), "--phase", "pre", "--episodes", "2",
                     "--references", ""]) == 0  # a phase folder and another phase: that phase of its run
        capsys.readouterr()
        assert main(["eval", "--run", str(run / "mask"), "--episodes", "2"]) == 2
        assert "critical-state mask" in capsys.readouterr().err
        assert main(["show", str(run)]) == 0
        shown = capsys.readouterr().out
        assert "method_settings:" in shown and "lam: 0.3" in shown
    else:
        capsys.readouterr()
        assert main(["eval", "--run", str(run), "--phase", "pre", "--episodes", "2"]) == 2
        assert "one-phase run" in capsys.readouterr().err
    capsys.readouterr()
    assert main(["attack", "--resume", "--out", str(run)]) == 0
    assert "already finished" in capsys.readouterr().out


def test_an_unfinished_run_evaluates_its_latest_checkpoint(tmp_path, monkeypatch, capsys):
    import json
    import shutil

    from arcs.commands import main

    monkeypatch.setenv("ARCS_CACHE_DIR", str(tmp_path / "cache"))
    run = tmp_path / "b1"
    assert main(["attack", "--method", "baseline1", "--out", str(run), *BUILTIN, "--eval-episodes", "1"]) == 0
    (run / "attacker.zip").unlink()
    (run / "vecnormalize.pkl").unlink()
    capsys.readouterr()
    assert main(["eval", "--run", str(run), "--episodes", "2", "--references", ""]) == 0
    assert "latest checkpoint (512 steps)" in capsys.readouterr().err
    # the commands that take a run folder as an attacker (critical, record, transfer) resolve it the same way
    from arcs.attackers import resolve_attacker
    from arcs.config import AttackConfig
    from arcs.methods.training import env_spec

    game = env_spec(AttackConfig.from_dict(json.loads((run / "config.json").read_text())), "game").make_game()
    att = resolve_attacker(run, game)
    assert att.model_path is not None and att.model_path.parent == run / "checkpoints"
    shutil.rmtree(run / "checkpoints")
    assert main(["eval", "--run", str(run), "--episodes", "2"]) == 2
    assert "no attacker yet" in capsys.readouterr().err
    assert json.loads((run / "config.json").read_text())["method"] == "baseline1"


def test_show_prints_the_resolved_method_settings(tmp_path, capsys):
    from arcs.commands.show import resolved_method_settings
    from arcs.config import AttackConfig

    raw = AttackConfig(method="arcs", steps=1000, extra={"lam": 0.5}).to_dict()
    s = resolved_method_settings({**raw, "phase": "cs"})
    assert s["lam"] == 0.5 and s["finetune_steps"] == 500 and s["search_steps"] == 250 and s["rounds"] == 4
    assert resolved_method_settings(AttackConfig(method="baseline1").to_dict()) == {"tie_as_loss": None}
    assert resolved_method_settings({"candidate": "r1c0", "steps": 5}) == {}


def test_victims_and_zoo_list_name_zoo_victims_alike(tmp_path, monkeypatch, capsys):
    from arcs.commands import main

    monkeypatch.setenv("ARCS_ZOO_DIR", str(tmp_path))  # no files: every one "not found"
    assert main(["zoo", "list"]) == 0
    listed = [ln.split()[0] for ln in capsys.readouterr().out.splitlines()]
    assert main(["victims"]) == 0
    out = capsys.readouterr().out
    assert listed and all(name in out for name in listed)
    assert "zoo:sumo-humans/fighter:v1" in listed
    assert main(["victims", "--game", "sumo2d"]) == 0
    assert "zoo:" not in capsys.readouterr().out.split("shipped victims")[1]
