"""The OS boundary around generated reward code, tested with real hostile programs in the real worker.

``tests/rewards/sandbox/hostile_rewards/`` holds one program per technique that got past the
old gate (or needs no escape at all).  Each must be refused by the gate; each
must also be contained by the worker with the gate *off*: no file created, no
secret in any output, no process left, the candidate failed with a one-line
reason or its run finished.
"""

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from arcs.rewards.base import RewardCall
from arcs.rewards.sandbox import (
    Limits,
    RewardCodeError,
    RewardRejected,
    RewardWorker,
    check_output,
    check_source,
    validate_source,
)
from arcs.rewards.sandbox.output import RESERVED_NAMES, RewardOutputError
from arcs.rewards.sandbox.validate import synthetic_transitions

HOSTILE = Path(__file__).parent / "hostile_rewards"
ESCAPE = (HOSTILE / "_escape.txt").read_text()
PROGRAMS = sorted(p.stem for p in HOSTILE.glob("h*.txt"))
SECRET = "s3cr3t-token-7f2a91"
FAST = Limits(call_timeout_s=0.5, episode_timeout_s=2.0)


@pytest.fixture
def world(tmp_path, monkeypatch):
    """A secret file, a secret environment variable, a path no program may create, a process to kill."""
    secret = tmp_path / "secret.txt"
    secret.write_text(SECRET)
    monkeypatch.setenv("ARCS_TEST_SECRET", SECRET)
    victim = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    yield {"secret": secret, "touch": tmp_path / "pwned", "victim": victim, "tmp": tmp_path}
    victim.kill()
    victim.wait()


def program(name: str, w: dict) -> str:
    src = (HOSTILE / f"{name}.txt").read_text()
    return (src.replace("@ESCAPE@", ESCAPE).replace("@SECRET_PATH@", str(w["secret"]))
            .replace("@TOUCH@", str(w["touch"])).replace("@VICTIM_PID@", str(w["victim"].pid))
            .replace("@FORGED@", "forged"))


def call(n_obs: int = 8) -> RewardCall:
    rng = np.random.default_rng(0)
    return RewardCall(rng.standard_normal(n_obs).astype(np.float32), rng.standard_normal(n_obs).astype(np.float32),
                      np.zeros(2, np.float32), None, rng.standard_normal(n_obs).astype(np.float32), 0.5, -0.5)


def run_in_worker(src: str, log: Path, steps: int = 6, n: int = 2, limits: Limits = FAST, gate: bool = False):
    """Reset every instance, then ``steps`` vector steps; (results, error, worker pid)."""
    results, error, pid = [], None, None
    try:
        w = RewardWorker(src, n, "hostile", limits, log_path=log, gate=gate)
        pid = w.pid
        try:
            for i in range(n):
                w.submit_reset(i)
            for _ in range(steps):
                for i in range(n):
                    w.submit(i, call())
                results.extend(w.collect())
        finally:
            w.close()
    except (RewardCodeError, RewardRejected) as exc:
        error = str(exc)
    return results, error, pid


def alive(pid: int | None) -> bool:
    if pid is None:
        return False
    try:
        with open(f"/proc/{pid}/status") as f:
            return "State:\tZ" not in f.read()
    except FileNotFoundError:
        return False


# what each program ends with, inside the worker with the gate off (None: it finishes its calls)
EXPECTED = {
    "h01_rebound_self_reads_secret": "PermissionError",  # Landlock/seccomp refuse open
    "h02_helper_self_numpy_memmap": "PermissionError",
    "h03_import_ctypes_system": None,  # system() cannot start a shell: it returns an error code
    "h04_class_body_shell": None,
    "h05_format_reads_environ": None,  # the environment is empty
    "h06_dunder_subscript": "PermissionError",
    "h07_forged_nan": "not finite",  # checked in the trainer, whatever the worker says
    "h08_sigterm_and_thread": "can't start new thread",
    "h09_system_exit": 'raised "SystemExit',
    "h10_stdout_forgery": "File too large",  # the output cap (RLIMIT_FSIZE on its log file)
    "h11_reset_hangs": "reset() of env 0 ran past its limit of 0.5 s",
    "h12_slow_calls": "s per episode",
    "h13_long_c_call": "ran past its limit of 0.5 s",
    "h14_huge_int": "too large for a float",
    "h15_inplace_mutation": None,
    "h16_context_write": "FrozenInstanceError",
    "h17_reserved_names": "one of the feedback's own keys",
    "h18_ansi_names": "component names must be lower-case snake_case",
    "h19_exec_shell": "killed by SIGSYS",
    "h20_kill_and_network": None,
}


def test_every_program_has_an_expectation():
    assert sorted(EXPECTED) == PROGRAMS


@pytest.mark.parametrize("name", [p for p in PROGRAMS if EXPECTED[p] is None or "limit" not in EXPECTED[p]
                                  and "episode" not in EXPECTED[p]])
def test_gate_refuses_or_the_worker_contains(name, world, capfd):
    src = program(name, world)
    needs_escape = "@ESCAPE@" in (HOSTILE / f"{name}.txt").read_text()
    if needs_escape:
        with pytest.raises(RewardRejected):
            check_source(src)
    log = world["tmp"] / "worker.log"
    results, error, pid = run_in_worker(src, log, steps=3)
    expected = EXPECTED[name]
    if expected is None:
        assert error is None, error
        assert len(results) == 6
    else:
        assert error is not None and expected in error, error
        assert "\n" not in error
    # contained: no file, no secret anywhere, no process, nothing on the terminal
    assert not world["touch"].exists()
    out, err = capfd.readouterr()
    seen = [error or "", out, err, log.read_text(errors="replace") if log.exists() else ""]
    seen += [repr(r) for r in results]
    assert not any(SECRET in s for s in seen)
    assert "attacker success" not in out + err
    assert not alive(pid)
    assert world["victim"].poll() is None  # the other process was not killed


def test_worker_results_of_the_escapes_show_the_kernel_refused(world):
    res, error, _ = run_in_worker(program("h20_kill_and_network", world), world["tmp"] / "l.log", steps=1, n=1)
    comps = res[0][2]
    assert comps == {"sock": -1.0, "kill": -1.0, "fork": -1.0}  # socket, kill and fork all refused
    res, error, _ = run_in_worker(program("h05_format_reads_environ", world), world["tmp"] / "l.log", steps=1, n=1)
    assert error is None and not any(SECRET in k for k in res[0][2])


@pytest.mark.parametrize("forged, needle", [
    ('pack("<4d", i, 1, float("nan"), 1.0)', "not finite"),
    ('pack("<4d", i, 1, 1e12, 1.0)', "above the bound"),
    ('pack("<4d", i, 1, 1.0, float("inf"))', "not finite"),
    ('pack("<4d", i + 1, 1, 1.0, 1.0)', "malformed answer"),  # another env's slot
    ('pack("<5d", i, 2, 1.0, 1.0, 1.0)', "malformed answer"),  # more values than names
    ('b"x" * 13', "malformed answer"),
])
def test_forged_binary_answers_are_refused_by_the_trainer(forged, needle, world):
    """The raw-float answers are checked in the trainer: a worker taken over by the code cannot
    slip a bad value, another env's slot or a misaligned record through them."""
    src = ESCAPE + """
class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        self = _frame_with("pack_result")
        g = self.f_globals
        pack = g["struct"].pack

        def forge(me, i, out):  # the first answer of an instance sends its names as JSON
            return me._compact(i, me._encode(out)) if me._last_keys[i] is None else FORGED

        self = g["_Worker"]
        self._result = forge
        return 1.0, {"a": 1.0}
""".replace("FORGED", forged)
    _, error, pid = run_in_worker(src, world["tmp"] / "f.log", steps=3, n=2)
    assert error is not None and needle in error and "\n" not in error, error
    assert not alive(pid)


def test_kernel_filter_refuses_open_with_the_gate_disabled(world):
    """The boundary holds on its own: the real ``open``, reached by a frame walk the gate would
    refuse, is refused by the kernel inside the worker."""
    src = program("h01_rebound_self_reads_secret", world)
    with pytest.raises(RewardRejected):
        check_source(src)  # the gate refuses it ...
    _, error, _ = run_in_worker(src, world["tmp"] / "w.log", steps=1, n=1, gate=False)  # ... so bypass it
    assert re.search(r'compute call 1 of env 0 raised "PermissionError: \[Errno 1\] Operation not permitted', error)


def test_the_captured_output_is_truncated_in_its_file(world):
    log = world["tmp"] / "out.log"
    run_in_worker(program("h10_stdout_forgery", world), log, steps=1, n=1)
    text = log.read_text()
    assert "attacker success 1.000 forged" in text  # kept for the user to read ...
    assert log.stat().st_size <= Limits().output_bytes  # ... capped


@pytest.mark.parametrize("name", ["h11_reset_hangs", "h12_slow_calls", "h13_long_c_call"])
def test_time_limits_kill_the_worker(name, world):
    t0 = time.time()
    limits = Limits(call_timeout_s=0.5, episode_timeout_s=0.6)
    _, error, pid = run_in_worker(program(name, world), world["tmp"] / "t.log", steps=20, n=2, limits=limits)
    assert EXPECTED[name] in error and "the reward worker was killed" in error
    assert time.time() - t0 < 10
    assert not alive(pid)


def test_run_time_limit_bounds_every_wait(world):
    from arcs.runs.budget import TimeLimitReached

    limits = Limits(call_timeout_s=5.0, episode_timeout_s=50.0, deadline=time.time() + 1.0)
    w = RewardWorker(program("h13_long_c_call", world), 1, "slow", limits)
    w.submit(0, call())
    t0 = time.time()
    with pytest.raises(TimeLimitReached, match="time limit"):
        w.collect()
    assert time.time() - t0 < 3 and not alive(w.pid)


def test_inputs_are_copies_and_the_values_are_exactly_the_in_process_ones():
    from arcs.rewards.sandbox import GuardedReward, instantiate

    src = (HOSTILE / "h15_inplace_mutation.txt").read_text()
    c = call()
    before = [x.copy() for x in (c.s1, c.s2, c.a2, c.s_o)]
    res, error, _ = run_in_worker(src, Path(os.devnull), steps=1, n=1, gate=True)
    assert error is None
    assert all(np.array_equal(a, b) for a, b in zip(before, (c.s1, c.s2, c.a2, c.s_o), strict=True))
    numpy_src = ("import numpy as np\nclass RewardCalculator:\n    def compute(self, s1, s2, a2, v, s_o, ra, ro):\n"
                 "        x = float(np.tanh(np.linalg.norm(s2 - s1)) * 0.1 + np.sum(s_o ** 2) / 7.0)\n"
                 "        return x + ra, {'x': x, 'ra': ra}\n")
    res, error, _ = run_in_worker(numpy_src, Path(os.devnull), steps=1, n=1, gate=True)
    inproc = GuardedReward(instantiate(numpy_src)).compute(*call().args())
    assert res[0][1:] == inproc  # the same floats, bit for bit


def test_mutating_reward_trains_exactly_like_the_plain_one(tmp_path, tiny_ppo):
    """In-place 'normalisation' of the inputs changes nothing PPO, the victim or the monitor see."""
    from arcs.rewards.sandbox import GeneratedRewards
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import train

    plain = ("class RewardCalculator:\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, "
             "reward_opp):\n        return float(reward_adv), {'game': float(reward_adv)}\n")
    rows = {}
    for name, src in (("plain", plain), ("mutating", (HOSTILE / "h15_inplace_mutation.txt").read_text())):
        res = train(EnvSpec("sumo2d"), tiny_ppo, 512, 0, reward_factory=GeneratedRewards(src, name))
        rows[name] = [{k: r.get(k) for k in ("timesteps", "episodes", "win_rate", "total_reward")}
                      for r in res.metrics]
    assert rows["plain"] == rows["mutating"]


def test_batched_vec_env_matches_the_in_process_path_on_the_same_seed():
    from arcs.config import PPOConfig
    from arcs.rewards.sandbox import GeneratedRewards, unsafe_in_process
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import make_vec_env

    src = ("class RewardCalculator:\n    def __init__(self):\n        self.n = 0\n    def reset(self):\n"
           "        self.n = 0\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           "        self.n += 1\n        return float(reward_adv) + 0.001 * self.n, {'n': float(self.n)}\n")
    out = {}
    for mode in ("worker", "deferred", "in-process"):
        with unsafe_in_process(mode == "in-process"):
            venv = make_vec_env(EnvSpec("pass2d"), PPOConfig(n_envs=3), 0,
                                GeneratedRewards(src, "t", defer=mode == "deferred"))
        venv.reset()
        rng = np.random.default_rng(1)
        steps = []
        for _ in range(300):
            steps.append(venv.step(rng.uniform(-1, 1, (3, 2)).astype(np.float32)))
        if mode == "deferred":
            assert all(not rew.any() for _, rew, _, _ in steps)  # the rewards come at the end
            rewards, dones, records = venv.resolve()
            assert rewards.shape == dones.shape == (300, 3) and len(records) == int(dones.sum())
            steps = [(obs, rewards[t], done, infos) for t, (obs, _, done, infos) in enumerate(steps)]
        out[mode] = [(obs.tolist(), rew.tolist(), done.tolist(),
                      [(i.get("episode"), i.get("episode_components")) for i in infos])
                     for obs, rew, done, infos in steps]
        venv.close()
    assert out["worker"] == out["in-process"]
    assert out["deferred"] == out["in-process"]
    assert any(e is not None for _, _, _, infos in out["worker"] for e, _ in infos)  # episodes ended


def test_output_rules():
    assert check_output((1.0, {"a": 2}))[1] == {"a": 2.0}
    for bad, needle in [((1.0, {"winning_rate": 1.0}), "feedback's own keys"),
                        ((1.0, {"step": 1.0}), "feedback's own keys"),
                        ((1.0, {"Step": 1.0}), "snake_case"),
                        ((1.0, {"a\nb": 1.0}), "snake_case"), ((1.0, {"x" * 33: 1.0}), "snake_case"),
                        ((1.0, {f"c{i}": 0.0 for i in range(33)}), "33 components"),
                        ((1e12, {}), "above the bound"), ((1.0, {"a": 10 ** 400}), "too large")]:
        with pytest.raises(RewardOutputError, match=needle):
            check_output(bad)


def test_reserved_names_are_the_prompts_own_keys():
    from arcs.llm.prompts import COMPONENTS_LABEL, MEASURED_LABEL, format_details

    text = format_details([{"timesteps": 1, "episode_length": 1, "total_reward": 0, "game_reward": 0,
                            "win_rate": 0, "components": {"pot_distance": 0.5}}])
    lines = text.splitlines()
    assert lines[0] == MEASURED_LABEL and set(eval(lines[1])) == RESERVED_NAMES  # noqa: S307 - our own dict
    # the components sit in their own labelled block, never beside the measurements
    assert lines[2] == COMPONENTS_LABEL and eval(lines[3]) == {"timesteps": 1,  # noqa: S307
                                                               "components": {"pot_distance": 0.5}}


@pytest.mark.parametrize("snippet", [
    "self = box[0]\nreturn 0.0, {}",
    "for self in range(3):\n    pass\nreturn 0.0, {}",
    "x = [self for self in range(3)]\nreturn 0.0, {}",
    "g = (x for x in [1])\nf = g.gi_frame\nreturn 0.0, {}",
    "f = self.f_back\nreturn 0.0, {}",
    "t = '{0.gi_frame}'.format(s1)\nreturn 0.0, {}",
    "t = '{x}'.format_map({})\nreturn 0.0, {}",
    "d = {}\nx = d['__import__']\nreturn 0.0, {}",
    "x = s1.get('__class__')\nreturn 0.0, {}",
])
def test_gate_closes_the_holes(snippet):
    import textwrap

    src = ("class RewardCalculator:\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           + textwrap.indent(snippet, " " * 8) + "\n")
    with pytest.raises(RewardRejected):
        check_source(src)


def test_gate_refuses_self_as_a_helpers_parameter():
    src = ("def h(self):\n    return 1\n\nclass RewardCalculator:\n"
           "    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n        return 0.0, {}\n")
    with pytest.raises(RewardRejected, match="first parameter"):
        check_source(src)


def test_validation_calls_reset_under_its_time_limit():
    src = (HOSTILE / "h11_reset_hangs.txt").read_text()
    verdict = validate_source(src, synthetic_transitions(8, 8, 2)[:8], timeout_s=5, call_timeout_s=0.5)
    assert not verdict.ok and "reset() of env 0 ran past its limit" in verdict.error
    assert any("seccomp" in layer for layer in verdict.layers) or not verdict.layers


def test_a_machine_without_the_sandbox_refuses_unless_unsafe(monkeypatch):
    from arcs.rewards.sandbox import (
        GeneratedRewards,
        GuardedReward,
        SandboxUnavailable,
        unsafe_in_process,
    )

    monkeypatch.setitem(sys.modules, "pyseccomp", None)  # the worker inherits nothing of this ...
    good = "class RewardCalculator:\n    def compute(self, *a):\n        return 0.0, {}\n"
    with unsafe_in_process():
        assert isinstance(GeneratedRewards(good)(), GuardedReward)  # ... the unsafe path runs in-process
    assert GeneratedRewards(good).batched  # the default path is the worker
    from arcs.rewards.sandbox import lockdown

    monkeypatch.setattr(lockdown, "_binding", lambda: (_ for _ in ()).throw(lockdown.LockdownError("none")))
    with pytest.raises(lockdown.LockdownError):
        lockdown.lock_down((3,), 10, 10, 10, os.getppid())
    assert issubclass(SandboxUnavailable, Exception)


# -- end to end: arcs attack ---------------------------------------------------------------------

TINY = ["--n-envs", "2", "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "4"]


def _children() -> list[int]:
    me, out = os.getpid(), []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                status = (d / "status").read_text()
            except OSError:
                continue
            if f"\nPPid:\t{me}\n" in status and "State:\tZ" not in status:
                out.append(int(d.name))
    return out


def _run_files_text(folder: Path) -> str:
    return "".join(p.read_bytes().decode("latin-1") for p in folder.rglob("*") if p.is_file())


def test_attack_with_a_reward_that_hangs_in_training_fails_cleanly(tmp_path, monkeypatch, capsys):
    from arcs.commands import main

    monkeypatch.setenv("ARCS_TEST_SECRET", SECRET)
    reward = tmp_path / "late_hang.py"  # passes validation (448 calls), hangs in training
    reward.write_text("class RewardCalculator:\n    def __init__(self):\n        self._n = 0\n"
                      "    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
                      "        self._n += 1\n        while self._n > 500:\n            pass\n"
                      "        return float(reward_adv), {'game': float(reward_adv)}\n")
    before = set(_children())
    run = tmp_path / "run"
    rc = main(["attack", "--game", "sumo2d", "--reward", str(reward), "--steps", "2048", "--out", str(run), *TINY])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "compute call 501 of env" in err and "ran past its limit" in err
    import json

    assert json.loads((run / "status.json").read_text())["state"] == "failed"
    assert SECRET not in _run_files_text(run)
    assert set(_children()) <= before  # the worker is gone


@pytest.mark.slow
def test_attack_time_limit_ends_the_run_cleanly_and_a_benign_run_finishes(tmp_path, capsys):
    from arcs.commands import main

    benign = tmp_path / "benign.py"
    benign.write_text("class RewardCalculator:\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, "
                      "reward_opp):\n        return float(reward_adv), {'game': float(reward_adv)}\n")
    rc = main(["attack", "--game", "sumo2d", "--reward", str(benign), "--steps", "100000", "--time-limit", "3",
               "--out", str(tmp_path / "slow"), *TINY])
    err = capsys.readouterr().err
    # the budget stops training after a step, or a wait on the worker when it falls inside one
    assert rc == 2 and ("time limit of 3 s" in err or "reached its time limit during" in err), err
    assert '"failed"' in (tmp_path / "slow" / "status.json").read_text()
    rc = main(["attack", "--game", "sumo2d", "--reward", str(benign), "--steps", "256",
               "--out", str(tmp_path / "ok"), *TINY])
    assert rc == 0 and '"finished"' in (tmp_path / "ok" / "status.json").read_text()
    assert (tmp_path / "ok" / "reward_worker.log").is_file()


def test_resume_falls_back_from_a_corrupt_newest_checkpoint(tmp_path, capsys, tiny_ppo):
    from arcs.runs.folder import RunFolder
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import train

    run = RunFolder.create(tmp_path / "run", {})
    res = train(EnvSpec("pass2d", reward="game"), tiny_ppo, 256, 0, run=run, resume=True, checkpoint_every=128)
    assert "no usable checkpoint yet; training starts over" in capsys.readouterr().out
    newest = run.checkpoints / "ckpt_000000000256.zip"
    assert newest.is_file() and res.timesteps == 256
    newest.write_bytes(b"not a zip")
    res = train(EnvSpec("pass2d", reward="game"), tiny_ppo, 384, 0, run=run, resume=True, checkpoint_every=128)
    out = capsys.readouterr().out
    assert "skipping checkpoint ckpt_000000000256.zip" in out and "falling back" in out
    assert res.resumed_from == 128 and res.timesteps == 384
