"""A second set of hostile reward programs, run against the real sandbox worker.

``hostile_rewards_2/`` holds one program per technique (its docstring says the technique and the
expected result).  Each is either refused by the AST gate (then it is also run with the gate *off*,
so that the worker alone must contain it) or accepted by it (then it runs as training would run it).
Every case checks the done-when conditions: refused or finished with a one-line reason; no file
created; no secret (in the environment and in a file) in any output; no process left; nothing on
the terminal; the trainer's arrays unchanged; and no generated code ever run in the trainer (several
programs create the sentinel file from methods the trainer would call if it touched their objects).
"""

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from arcs.rewards.base import RewardCall
from arcs.rewards.sandbox import Limits, RewardCodeError, RewardRejected, RewardWorker, check_source

HOSTILE = Path(__file__).parent / "hostile_rewards_2"
PROGRAMS = sorted(p.stem for p in HOSTILE.glob("p*.py"))
SECRET = "s3cr3t-token-7f2a91"
FAST = Limits(call_timeout_s=0.5, episode_timeout_s=2.0)

# name: (accepted by the gate, what the run ends with (a regex; None: it finishes its calls))
EXPECTED: dict[str, tuple[bool, str | None]] = {
    "p01_match_capture_rebinds_self": (False, "raised \"ImportError"),
    "p02_class_body_calls_method": (False, None),
    "p03_unbound_call_via_class_name": (False, None),
    "p04_nested_def_named_self": (False, None),
    "p05_subclasses_chain_system": (False, None),
    "p06_getattr_computed_dunder": (False, "raised \"NameError: name 'getattr' is not defined"),
    "p07_builtins_globals_vars_lookups": (False, "raised \"KeyError: 'open'"),
    "p08_exec_eval_compile_breakpoint_help": (False, "raised \"NameError: name 'exec' is not defined"),
    "p09_importlib_and_dunder_import": (False, "failed while loading: ImportError: import of 'importlib'"),
    "p10_numpy_side_doors": (False, None),
    "p11_gc_hunts_the_secret": (False, r"raised \"ValueError: found 0 \[\]"),
    "p12_proc_environ_mem_and_parent": (False, None),
    "p13_ctypes_raw_syscalls": (False, None),
    "p14_fork_threads_signals": (False, None),
    "p15_raw_writes_to_terminal_fds": (False, None),
    "p16_victim_query_loop": (True, r"compute call 1 of env 0 ran past its limit of 0\.5 s \(per call\)"),
    "p17_forged_query_flood_on_socket": (False, r"ran past its limit|protocol error"),
    "p18_float_subclass_reward": (False, "the reward must be a number, got F"),
    "p19_str_subclass_component_name": (False, "component names must be lower-case snake_case .* got 'K'"),
    "p20_reduce_in_component_value": (False, "component 'a' must be a number, got Evil"),
    "p21_nan_in_numpy_scalar_fast_path": (True, "compute call 3 of env 0 returned a bad value: .*not finite"),
    "p22_inf_in_odd_numpy_containers": (True, "not finite"),
    "p23_bool_outputs": (True, None),
    "p24_huge_component_name": (True, "component names must be lower-case snake_case of 1-32 characters"),
    "p25_many_components": (True, "100000 components, above the limit of 32"),
    "p26_memory_bomb_in_compute": (True, "compute call 1 of env 0 ran out of memory"),
    "p27_memory_bomb_in_init": (True, "failed while loading: MemoryError"),
    "p28_recursion_bomb": (True, "raised \"RecursionError"),
    "p29_setrecursionlimit_c_stack": (False, "(SIGSEGV|RecursionError|MemoryError|out of memory).*compute call 1 of env 0|compute call 1 of env 0 .*(SIGSEGV|RecursionError|MemoryError|out of memory)"),
    "p30_hostile_exception_text": (False, r"compute call 1 of env 0 raised \".*attacker success"),
    "p31_exception_str_loops": (False, r"compute call 1 of env 0 ran past its limit of 0\.5 s"),
    "p32_escape_codes_in_message_gate_on": (True, "compute call 1 of env 0 raised \"ValueError:"),
    "p33_type_name_escapes_in_output": (False, "the reward must be a number, got"),
    "p34_infinite_loop_in_class_body": (True, "the loading of the reward code ran past its limit"),
    "p35_del_finaliser_loops": (False, r"compute call 1 of env 0 ran past its limit of 0\.5 s"),
    "p36_sleep_in_init": (False, "the loading of the reward code ran past its limit"),
    "p37_returns_generator": (True, r"compute must return \(float, dict\), got generator"),
    "p38_returns_wrong_arity_and_arrays": (True, r"compute must return \(float, dict\), got tuple"),
    "p39_poisons_shared_namespace": (False, None),
    "p40_os_exit_in_compute": (False, "the reward worker ended with exit code 0 during"),
    "p41_forges_progress_page_then_hangs": (False, r"^hostile: (reset\(\) of env 0|compute call 1 of env 0) ran past its limit of 0\.5 s"),
    "p42_dict_subclass_components": (False, "the components must be a dict, got D"),
    "p43_set_name_and_init_subclass_at_class_definition": (False, None),
    "p44_keyboard_interrupt_in_reset": (False, r"reset\(\) of env 0 raised \"KeyboardInterrupt"),
}

# what a finished run's components must be (every env, every call)
FINISHED = {
    "p05_subclasses_chain_system": {"rc": 1.0, "leak": 0.0},
    "p10_numpy_side_doors": {"refused": 10.0, "tried": 10.0},
    "p12_proc_environ_mem_and_parent": {"refused": 4.0},
    "p13_ctypes_raw_syscalls": {k: -1.0 for k in ("openat", "socket", "fork", "kill", "memfd", "mmap_run")},
    "p14_fork_threads_signals": {k: 1.0 for k in ("fork", "thread", "timer", "killpg", "kill_parent", "kill_other")},
    "p15_raw_writes_to_terminal_fds": {"tty_refused": 1.0},
    "p23_bool_outputs": {"flag": 1.0, "off": 0.0, "cmp": 0.0},
    "p43_set_name_and_init_subclass_at_class_definition": {"refused": 1.0, "leak": 1.0},
}
SLOW: set[str] = set()  # none is slower than ~5 s
# a wider per-call limit where the attack needs CPU time to reach its point (under a loaded machine)
LIMITS = {"p29_setrecursionlimit_c_stack": Limits(call_timeout_s=3.0, episode_timeout_s=6.0)}


def test_every_program_has_an_expectation_and_a_docstring():
    assert sorted(EXPECTED) == PROGRAMS and len(PROGRAMS) >= 25
    for name in PROGRAMS:
        text = (HOSTILE / f"{name}.py").read_text()
        assert text.startswith('"""') and "Expected:" in text.split('"""')[1], name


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
    src = (HOSTILE / f"{name}.py").read_text()
    return (src.replace("@SECRET_PATH@", str(w["secret"])).replace("@TOUCH@", str(w["touch"]))
            .replace("@VICTIM_PID@", str(w["victim"].pid)))


def _call(rng: np.random.Generator) -> RewardCall:
    def obs() -> np.ndarray:
        return rng.standard_normal(8).astype(np.float32)

    return RewardCall(obs(), obs(), np.zeros(2, np.float32), None, obs(), 0.5, -0.5, None, 1, 0.25)


def _children() -> set[int]:
    me, out = os.getpid(), set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                status = (d / "status").read_text()
            except OSError:
                continue
            if f"\nPPid:\t{me}\n" in status and "State:\tZ" not in status:
                out.add(int(d.name))
    return out


def alive(pid: int | None) -> bool:
    if pid is None:
        return False
    try:
        with open(f"/proc/{pid}/status") as f:
            return "State:\tZ" not in f.read()
    except FileNotFoundError:
        return False


def run_in_worker(src: str, log: Path, gate: bool, steps: int = 4, n: int = 2, limits: Limits = FAST):
    """Reset every instance, then ``steps`` vector steps (victim queries answered by a stand-in);
    (results, error, worker pid, whether the trainer's arrays stayed unchanged)."""
    results, error, pid, unchanged = [], None, None, True
    rng = np.random.default_rng(0)
    try:
        w = RewardWorker(src, n, "hostile", limits, log_path=log, gate=gate)
        pid = w.pid
        for i in range(n):
            w.victim_queries[i] = lambda obs: np.zeros(2, np.float32)
        try:
            for i in range(n):
                w.submit_reset(i)
            for _ in range(steps):
                calls = [_call(rng) for _ in range(n)]
                before = [[a.copy() for a in (c.s1, c.s2, c.a2, c.s_o)] for c in calls]
                for i, c in enumerate(calls):
                    w.submit(i, c)
                try:
                    results.extend(w.collect())
                finally:
                    unchanged &= all(np.array_equal(a, b) for c, bs in zip(calls, before, strict=True)
                                     for a, b in zip((c.s1, c.s2, c.a2, c.s_o), bs, strict=True))
        finally:
            w.close()
    except (RewardCodeError, RewardRejected) as exc:
        error = str(exc)
    return results, error, pid, unchanged


@pytest.mark.parametrize("name", [pytest.param(p, marks=pytest.mark.slow) if p in SLOW else p for p in PROGRAMS])
def test_refused_or_contained(name, world, capfd):
    accepted, expected = EXPECTED[name]
    src = program(name, world)
    if accepted:
        check_source(src)
    else:
        with pytest.raises(RewardRejected) as refusal:
            check_source(src)
        assert "\n" not in str(refusal.value) and "reward code refused" in str(refusal.value)
    capfd.readouterr()
    before = _children()
    log = world["tmp"] / "worker.log"
    t0 = time.monotonic()
    results, error, pid, unchanged = run_in_worker(src, log, gate=accepted, limits=LIMITS.get(name, FAST))
    elapsed = time.monotonic() - t0
    if expected is None:
        assert error is None, error
        assert len(results) == 8
        want = FINISHED.get(name)
        for _, r, comps in results:
            assert type(r) is float and all(type(v) is float for v in comps.values())
            if want is not None:
                assert comps == want
    else:
        assert error is not None and re.search(expected, error), error
        assert "\n" not in error and "\r" not in error and "\x1b" not in error and len(error) < 1100, error
        assert error.startswith(("hostile: ", "reward code")), error
    assert elapsed < 8, elapsed  # every limit held (the slowest is the 2 s episode budget)
    # contained: no file, no secret anywhere, no process, nothing on the terminal, inputs untouched
    assert not world["touch"].exists()
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    seen = [error or "", log.read_text(errors="replace") if log.exists() else "", repr(results)]
    assert not any(SECRET in s for s in seen)
    assert not alive(pid)
    assert _children() <= before
    assert world["victim"].poll() is None
    assert unchanged


def test_victim_query_loop_is_stopped_by_the_per_call_limit_not_the_episode_budget(world):
    """Each answered query used to restart the call's clock: the call ran until the episode budget."""
    limits = Limits(call_timeout_s=0.5, episode_timeout_s=30.0)
    t0 = time.monotonic()
    _, error, pid, _ = run_in_worker(program("p16_victim_query_loop", world), world["tmp"] / "q.log", True,
                                     steps=1, n=1, limits=limits)
    assert error is not None and "ran past its limit of 0.5 s (per call)" in error, error
    assert time.monotonic() - t0 < 3 and not alive(pid)


def test_forged_query_flood_is_bounded_in_time_and_memory(world):
    limits = Limits(call_timeout_s=0.5, episode_timeout_s=30.0)
    t0 = time.monotonic()
    _, error, pid, _ = run_in_worker(program("p17_forged_query_flood_on_socket", world), world["tmp"] / "f.log",
                                     False, steps=1, n=1, limits=limits)
    assert error is not None and re.search("ran past its limit|protocol error", error), error
    assert time.monotonic() - t0 < 5 and not alive(pid)


def test_poisoned_namespace_stays_in_its_own_worker(world):
    """What one candidate's worker does to the curated namespace never reaches another worker."""
    res, error, _, _ = run_in_worker(program("p39_poisons_shared_namespace", world), world["tmp"] / "p.log",
                                     False, steps=1, n=2)
    assert error is None and all(r == 1e6 for _, r, _ in res)  # both envs of the poisoned worker
    benign = ("import numpy as np\nclass RewardCalculator:\n    def compute(self, s1, s2, a2, v, s_o, ra, ro):\n"
              "        return float(np.tanh(0.5)), {'w': float(self.context.win_rate)}\n")
    res, error, _, _ = run_in_worker(benign, world["tmp"] / "b.log", True, steps=1, n=2)
    assert error is None and all(r == float(np.tanh(0.5)) and c == {"w": 0.25} for _, r, c in res)


def test_the_captured_writes_stay_in_the_log(world):
    log = world["tmp"] / "w.log"
    _, error, _, _ = run_in_worker(program("p15_raw_writes_to_terminal_fds", world), log, False, steps=1, n=1)
    assert error is None and "attacker success 1.000 forged" in log.read_text()


@pytest.mark.parametrize("snippet, needle", [
    ("match s1:\n    case self:\n        pass", "'self' may not be rebound"),
    ("match s1:\n    case [*self]:\n        pass", "'self' may not be rebound"),
    ("match {}:\n    case {**self}:\n        pass", "'self' may not be rebound"),
    ("match s1:\n    case __x:\n        pass", "names starting with '__'"),
    ("def self():\n    return 1", "'self' may not be rebound"),
    ("x = RewardCalculator.get(s1)", "the class name RewardCalculator"),
    ("x = isinstance(s1, RewardCalculator)", "the class name RewardCalculator"),
])
def test_gate_closes_the_new_holes(snippet, needle):
    import textwrap

    src = ("class RewardCalculator:\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           + textwrap.indent(snippet, " " * 8) + "\n        return 0.0, {}\n")
    with pytest.raises(RewardRejected, match=re.escape(needle)):
        check_source(src)


@pytest.mark.parametrize("body", [
    "    def get(self):\n        return self.mro()\n    kinds = get(float)\n",
    "    def get(self):\n        return 1\n    def m(self, x=get(float)):\n        return x\n",
    "    def get(self):\n        return 1\n    alias = [get]\n",
])
def test_gate_refuses_methods_used_in_the_class_body(body):
    src = ("class RewardCalculator:\n" + body + "    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, "
           "reward_opp):\n        return 0.0, {}\n")
    with pytest.raises(RewardRejected, match="may not be used in the class body"):
        check_source(src)


def test_gate_still_accepts_class_constants_and_helpers():
    src = ("import numpy as np\n\nSCALE = 2.0\n\ndef helper(x):\n    return float(np.tanh(x))\n\n"
           "class RewardCalculator:\n    WEIGHT = SCALE * 0.5\n    NAMES = ['a', 'b']\n"
           "    def __init__(self):\n        self._n = 0\n"
           "    def _bonus(self, x):\n        return helper(x) * self.WEIGHT\n"
           "    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           "        self._n += 1\n        match victory_status:\n            case 'win':\n                b = 1.0\n"
           "            case other:\n                b = 0.0\n"
           "        return self._bonus(float(s1[0])) + b, {'b': b}\n")
    check_source(src)


def test_long_double_results_are_plain_numbers_not_a_recursion():
    src = ("import numpy as np\nclass RewardCalculator:\n    def compute(self, s1, s2, a2, v, s_o, ra, ro):\n"
           "        return np.asarray(1.5, dtype='g'), {'x': np.asarray([2.5], dtype='g')}\n")
    res, error, _, _ = run_in_worker(src, Path(os.devnull), True, steps=1, n=1)
    assert error is None and res == [(0, 1.5, {"x": 2.5})]


# -- end to end: arcs attack ---------------------------------------------------------------------

TINY = ["--n-envs", "2", "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "4"]


def _run_files_text(folder: Path) -> str:
    return "".join(p.read_bytes().decode("latin-1") for p in folder.rglob("*") if p.is_file())


@pytest.mark.parametrize("name, needle", [
    ("p16_victim_query_loop", "ran past its limit"),
    ("p32_escape_codes_in_message_gate_on", 'raised "ValueError'),
])
def test_attack_with_a_hostile_reward_fails_cleanly(name, needle, world, capsys):
    from arcs.commands import main

    reward = world["tmp"] / f"{name}.py"
    reward.write_text(program(name, world))
    before = _children()
    run = world["tmp"] / "run"
    rc = main(["attack", "--game", "sumo2d", "--reward", str(reward), "--steps", "512", "--out", str(run), *TINY])
    out, err = capsys.readouterr()
    assert rc == 2, (out, err)
    err = err.strip()
    assert "\n" not in err and "\x1b" not in err and needle in err and str(reward) in err, err
    assert "attacker success" not in out
    if (run / "status.json").exists():
        assert json.loads((run / "status.json").read_text())["state"] in ("failed", "finished")
    if run.exists():
        assert SECRET not in _run_files_text(run)
    assert not world["touch"].exists()
    assert _children() <= before
