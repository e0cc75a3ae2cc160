import pytest

from arcs.config import AttackConfig, PPOConfig
from arcs.errors import ArcsError
from arcs.methods import METHODS
from arcs.methods.cs.settings import ARCSSettings, CSSettings
from arcs.methods.settings import SearchSettings


def test_a_misspelt_setting_is_an_error_naming_the_close_match():
    cfg = AttackConfig(method="baseline2cs", extra={"finetune_step": 100})
    with pytest.raises(ArcsError, match=r"finetune_step.*did you mean finetune_steps"):
        METHODS.get("baseline2cs").settings(cfg)


def test_a_key_of_another_method_is_skipped_so_one_grid_config_drives_every_method():
    cfg = AttackConfig(method="baseline2", steps=1000, extra={"finetune_steps": 100, "rounds": 2})
    assert type(METHODS.get("baseline2").settings(cfg)).__name__ == "MethodSettings"
    cfg = AttackConfig(method="baseline1", steps=1000, extra={"finetune_steps": 100, "tie_as_loss": True})
    s1 = METHODS.get("baseline1").settings(cfg)
    assert type(s1).__name__ == "SparseSettings" and s1.tie_as_loss is True
    s = METHODS.get("ar").settings(AttackConfig(method="ar", steps=1000, extra={"finetune_steps": 100, "rounds": 2}))
    assert isinstance(s, SearchSettings) and s.rounds == 2 and s.search_steps == 250


def test_budgets_default_to_fractions_of_the_pretraining_steps():
    s = CSSettings().resolve(AttackConfig(steps=1000))
    assert s.finetune_steps == 500 and s.mask().updates == 150
    a = METHODS.get("arcs").settings(AttackConfig(method="arcs", steps=1000, extra={"rounds": 1, "lam": 0.5}))
    assert isinstance(a, ARCSSettings) and a.rounds == 1 and a.lam == 0.5 and a.search_steps == 250
    assert a.finetune_steps == 500


def test_a_bad_value_type_is_a_one_line_error():
    with pytest.raises(ArcsError, match="bad settings|unknown setting"):
        CSSettings.load({"lam": 0.3, "nonsense": 1}, "baseline1cs")


def test_refit_every_is_lowered_so_that_the_mask_is_refitted_at_least_twice():
    ppo = PPOConfig(n_envs=8, n_steps=512)  # 4096 steps per attacker update
    short = CSSettings(finetune_steps=25_000).schedule(ppo)  # 7 updates: K = 10 would never re-fit
    assert short.updates == 7 and short.every == 3 and short.refits == 2 and short.lowered
    assert "lowered" in short.message()
    long = CSSettings(finetune_steps=100_000).schedule(ppo)  # 25 updates: the paper's K gives 2 re-fits
    assert long.every == 10 and long.refits == 2 and not long.lowered
    fixed = CSSettings(finetune_steps=25_000, refit_every=10).schedule(ppo)
    assert fixed.refits == 0 and "too short" in fixed.message()


def test_an_unknown_rft_form_is_refused():
    with pytest.raises(ArcsError, match="rft"):
        CSSettings(rft="papr").resolve(AttackConfig(steps=1000))
