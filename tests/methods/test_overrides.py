"""--set KEY=VALUE overrides, arcs show, arcs --version and python -m arcs."""

from __future__ import annotations

import subprocess
import sys

import pytest

from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.methods.overrides import apply_overrides


def test_overrides_are_typed_and_land_where_they_belong():
    cfg = AttackConfig(method="arcs")
    applied = apply_overrides(cfg, ["ppo.learning_rate=1e-4", "ppo.net_arch=[32, 32]", "ppo.norm_reward=false",
                                    "steps=1234", "critical.c1=12", "search.rounds=2", "lam=0.5",
                                    "finetune_steps=none"])
    assert cfg.ppo.learning_rate == 1e-4 and cfg.ppo.net_arch == [32, 32] and cfg.ppo.norm_reward is False
    assert cfg.steps == 1234
    assert cfg.extra == {"c1": 12, "rounds": 2, "lam": 0.5, "finetune_steps": None}
    assert applied[0] == ("ppo.learning_rate", 1e-4)
    from arcs.methods.registry import METHODS

    settings = METHODS.get("arcs").settings(cfg)  # the strict loader accepts what --set wrote
    assert settings.c1 == 12 and settings.lam == 0.5


@pytest.mark.parametrize("item, message", [
    ("ppo.lerning_rate=1", "did you mean ppo.learning_rate"),
    ("critical.c1=twelve", "expected a value of type int"),
    ("lamda=0.1", "did you mean lam"),
    ("steps", "write KEY=VALUE"),
    ("nosuch.thing=1", "no such setting"),
])
def test_a_bad_override_is_an_error_that_helps(item, message):
    with pytest.raises(ArcsError, match=message):
        apply_overrides(AttackConfig(method="arcs"), [item])


def test_a_setting_of_another_method_is_refused_wherever_overrides_are_applied():
    with pytest.raises(ArcsError, match="method baseline1 has no setting lam"):
        apply_overrides(AttackConfig(method="baseline1"), ["lam=0.5"])
    cfg = AttackConfig(method="baseline1")
    apply_overrides(cfg, ["method=arcs", "lam=0.5"])  # the method the items pick
    assert cfg.method == "arcs" and cfg.extra == {"lam": 0.5}


def test_the_cli_saves_the_overridden_config_and_show_prints_it(tmp_path, capsys):
    from arcs.commands import main

    out = tmp_path / "run"
    rc = main(["attack", "--game", "pass2d", "--steps", "256", "--out", str(out), "--eval-episodes", "4",
               "--n-envs", "2", "--n-steps", "64", "--set", "ppo.learning_rate=0.001", "--set", "eval_seed=5"])
    assert rc == 0
    capsys.readouterr()
    assert main(["show", str(out)]) == 0
    shown = capsys.readouterr().out
    assert "learning_rate: 0.001" in shown and "eval_seed: 5" in shown and "finished" in shown
    assert "# zero: success" in shown and "# attacker: success" in shown
    assert main(["attack", "--resume", "--out", str(out), "--set", "steps=1"]) == 2


def test_version_and_python_dash_m():
    import arcs

    out = subprocess.run([sys.executable, "-m", "arcs", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"arcs {arcs.__version__}"


def test_per_game_method_defaults_sit_between_the_typed_defaults_and_the_users_settings(tmp_path, monkeypatch,
                                                                                       capsys):
    import json

    from arcs.commands import main

    tiny = ["--steps", "256", "--eval-episodes", "4", "--n-envs", "2", "--batch-size", "64", "--n-epochs", "1"]
    assert main(["attack", "--game", "pass2d", "--out", str(tmp_path / "a"), *tiny]) == 0
    assert "defaults: " in capsys.readouterr().out
    assert json.loads((tmp_path / "a" / "config.json").read_text())["ppo"]["n_steps"] == 512  # baseline1.yaml
    assert main(["attack", "--game", "pass2d", "--out", str(tmp_path / "b"), "--set", "ppo.n_steps=128", *tiny]) == 0
    assert json.loads((tmp_path / "b" / "config.json").read_text())["ppo"]["n_steps"] == 128  # --set wins
    own = tmp_path / "hp"
    own.mkdir()
    (own / "baseline1.yaml").write_text("pass2d:\n  ppo: {n_steps: 64}\n  eval_episode: 3\n")  # a typo
    monkeypatch.setenv("ARCS_HYPERPARAMS", str(own))
    assert main(["attack", "--game", "pass2d", "--out", str(tmp_path / "c"), *tiny]) == 2
    assert "eval_episode" in capsys.readouterr().err


@pytest.mark.parametrize("method, item", [("arcs", "ppo.lerning_rate=1"), ("arcs", "lamda=0.1"), ("arcs", "nosuch.thing=1"),
                                          ("baseline1", "critical.c3=1"), ("baseline1", "stepz=3")])
def test_every_unknown_key_gets_one_refusal_naming_the_methods_ppos_and_the_runs_settings(method, item):
    with pytest.raises(ArcsError) as err:
        apply_overrides(AttackConfig(method=method), [item])
    text = str(err.value)
    assert text.startswith(f"--set {item.partition('=')[0]}: no such setting")
    assert f"method {method}: " in text and "PPO: ppo.NAME (learning_rate" in text and "the run's: game" in text
