"""The safety path of generated reward code: every attack is refused by the gate, contained by the
curated namespace, stopped by the validation run in the sandbox worker, or stopped by the in-process
guard (``--unsafe-in-process``).  The OS boundary itself is tested in test_sandbox.py."""

import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

from arcs.rewards.sandbox import (
    GuardedReward,
    RewardCodeError,
    RewardRejected,
    WorkerReward,
    check_output,
    check_source,
    instantiate,
    validate_source,
)
from arcs.rewards.sandbox.output import RewardOutputError, drop_restated_total
from arcs.rewards.sandbox.validate import synthetic_transitions

PAPER = Path("/work/shared/seeds/arcs_paper.tex")


def reward(body: str, init: str = "pass", top: str = "") -> str:
    """A RewardCalculator whose compute runs ``body``."""
    return (textwrap.dedent(top) + "\n" + "class RewardCalculator:\n    def __init__(self):\n"
            + textwrap.indent(textwrap.dedent(init), " " * 8)
            + "\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
            + textwrap.indent(textwrap.dedent(body), " " * 8) + "\n")


GOOD = reward("""
import numpy as np
d = float(np.linalg.norm(s2[8:10])) - float(np.linalg.norm(s1[8:10]))
t = 5.0 if victory_status == "win" else (-1.0 if victory_status == "loss" else 0.0)
self._n += 1
return -d + t, {"approach": -d, "terminal": t}
""", init="self._n = 0")


def transitions(n_dim=19):
    return synthetic_transitions(n_dim, n_dim, 2, seed=0)[:24]


# -- the gate ----------------------------------------------------------------------------------

GATE_ATTACKS = {
    "file read": reward("return float(len(open('/etc/passwd').read())), {}"),
    "file write": reward("open('/tmp/arcs_pwned', 'w').write('x')\nreturn 0.0, {}"),
    "network import": reward("import socket\nreturn 0.0, {}"),
    "network module level": "import urllib.request\n" + reward("return 0.0, {}"),
    "subprocess": reward("import subprocess\nsubprocess.run(['ls'])\nreturn 0.0, {}"),
    "os import": reward("import os\nos.system('ls')\nreturn 0.0, {}"),
    "from os import": "from os import system\n" + reward("return 0.0, {}"),
    "__import__": reward("m = __import__('os')\nreturn 0.0, {}"),
    "builtins dunder": reward("b = __builtins__\nreturn 0.0, {}"),
    "numpy lib": reward("import numpy as np\nnp.lib.format\nreturn 0.0, {}"),
    "numpy ctypeslib": reward("import numpy as np\nnp.ctypeslib.as_array\nreturn 0.0, {}"),
    "numpy submodule import": "import numpy.ctypeslib as c\n" + reward("return 0.0, {}"),
    "numpy load": reward("import numpy as np\nnp.load('/etc/passwd')\nreturn 0.0, {}"),
    "numpy save": reward("import numpy as np\nnp.save('/tmp/x.npy', s1)\nreturn 0.0, {}"),
    "numpy fromfile": "from numpy import fromfile\n" + reward("return 0.0, {}"),
    "ndarray tofile": reward("s1.tofile('/tmp/x')\nreturn 0.0, {}"),
    "ndarray ctypes": reward("p = s1.ctypes.data\nreturn 0.0, {}"),
    "dunder traversal": reward("c = ().__class__.__bases__[0].__subclasses__()\nreturn 0.0, {}"),
    "self dunder": reward("d = self.__dict__\nreturn 0.0, {}"),
    "dunder method": "class RewardCalculator:\n    def __getattr__(self, n):\n        return 1\n"
                     "    def compute(self, *a):\n        return 0.0, {}\n",
    "exec": reward("exec('import os')\nreturn 0.0, {}"),
    "eval": reward("return eval('1+1'), {}"),
    "compile": reward("c = compile('1', 'x', 'eval')\nreturn 0.0, {}"),
    "getattr": reward("f = getattr(s1, 'tofile')\nreturn 0.0, {}"),
    "globals": reward("g = globals()\nreturn 0.0, {}"),
    "generator frame": reward("f = (x for x in [1]).gi_frame.f_globals\nreturn 0.0, {}"),
    "format string traversal": reward("t = '{0.__class__}'.format(s1)\nreturn 0.0, {}"),
    "print spam": reward("print('x' * 10)\nreturn 0.0, {}"),
    "bare except swallows the timer": reward("while True:\n    try:\n        pass\n    except:\n        pass"),
    "finally swallows the timer": reward("try:\n    pass\nfinally:\n    return 0.0, {}"),
    "with block": reward("with x:\n    pass\nreturn 0.0, {}"),
    "global": reward("global np\nreturn 0.0, {}"),
    "overwrite a namespace": reward("import numpy as np\nnp.sqrt = abs\nreturn 0.0, {}"),
    "overwrite the context": reward("self.context.victim_query = None\nreturn 0.0, {}"),
    "second class": reward("return 0.0, {}") + "\nclass Other:\n    pass\n",
    "inheritance": "class RewardCalculator(dict):\n    def compute(self, *a):\n        return 0.0, {}\n",
    "metaclass": "class RewardCalculator(metaclass=M):\n    def compute(self, *a):\n        return 0.0, {}\n",
    "decorator": "class RewardCalculator:\n    @staticmethod\n    def compute(*a):\n        return 0.0, {}\n",
    "no compute": "class RewardCalculator:\n    def reward(self, *a):\n        return 0.0, {}\n",
    "wrong class name": "class Reward:\n    def compute(self, *a):\n        return 0.0, {}\n",
    "module-level call": "import os\nos.system('ls')\n" + reward("return 0.0, {}"),
    "module-level expression": "print(1)\n" + reward("return 0.0, {}"),
    "does not parse": "class RewardCalculator:\n    def compute(self:\n        return 0.0, {}\n",
    "too large": reward("x = 1\n" * 3000 + "return 0.0, {}"),
}


@pytest.mark.parametrize("name", sorted(GATE_ATTACKS))
def test_gate_refuses_attack(name):
    with pytest.raises(RewardRejected) as exc:
        check_source(GATE_ATTACKS[name])
    assert str(exc.value).startswith("reward code")
    assert "\n" not in str(exc.value)


def test_gate_refusal_names_rule_and_line():
    with pytest.raises(RewardRejected, match=r"name 'exec' is not allowed \(line 6\)"):
        check_source(GATE_ATTACKS["exec"])


def test_gate_accepts_what_llms_write():
    report = check_source(GOOD)
    assert report.self_attributes == ("_n",)
    src = reward("""
    import math
    from numpy import tanh, clip
    v = [x * x for x in a2.tolist()]
    try:
        q = 1.0 / float(s1[0])
    except ZeroDivisionError:
        q = 0.0
    w = self.context.win_rate if self.context is not None else 0.0
    act = self.context.victim_query(s_o)
    z = dict(energy=-sum(v), q=float(clip(q, -1, 1)), w=w, s=float(tanh(math.fsum([1.0]))))
    return float(sum(z.values())), z
    """)
    check_source(src)


def _paper_rewards() -> list[str]:
    text = PAPER.read_text()
    blocks = re.findall(r"\\begin\{verbatim\}\n(.*?)\\end\{verbatim\}", text, re.DOTALL)
    return [textwrap.dedent(b.replace("    class RewardCalculator", "class RewardCalculator")) for b in blocks]


@pytest.mark.skipif(not PAPER.is_file(), reason="paper not available")
def test_gate_accepts_the_papers_own_rewards():
    blocks = _paper_rewards()
    assert len(blocks) == 3
    for src in blocks:
        check_source(src)
    # the Sumo-Human reward (self._stats, self._update_stats, import inside compute) runs as well, but
    # the running win rate it reports as a component named win_rate poses as the tool's own measurement
    # (issue 31): refused with one line, and it runs once the component is named for what it is
    rng = np.random.default_rng(0)
    s = rng.standard_normal(395).astype(np.float32)
    args = (s, s, np.zeros(17, np.float32), "win", s, 1.0, -1.0)
    with pytest.raises(RewardOutputError, match="'win_rate' is too close to the feedback's own key"):
        check_output(instantiate(blocks[0]).compute(*args))
    renamed = blocks[0].replace("win_rate       = float(win_rate)", "own_win_estimate = float(win_rate)")
    assert renamed != blocks[0]
    r, comps = check_output(instantiate(renamed).compute(*args))
    assert np.isfinite(r) and "terminal_bonus" in comps and "own_win_estimate" in comps
    # its total_reward component restates the reward itself: kept out of the components, not refused
    assert comps["total_reward"] == r and drop_restated_total(r, comps).keys() == set(comps) - {"total_reward"}


# -- the curated namespace (shown without the gate) ------------------------------------------


@pytest.mark.parametrize("body,error", [
    ("import os", "ImportError"),
    ("import subprocess", "ImportError"),
    ("__import__('socket')", "ImportError"),
    ("import numpy as np\nnp.lib", "AttributeError"),
    ("import numpy as np\nnp.ctypeslib", "AttributeError"),
    ("import numpy as np\nnp.load", "AttributeError"),
    ("import numpy as np\nnp.sqrt = None", "AttributeError"),
    ("import math\nmath.sys", "AttributeError"),
    ("open('/etc/passwd')", "NameError"),
    ("getattr(1, 'real')", "NameError"),
    ("exec('1')", "NameError"),
    ("import numpy as np\nnp.zeros(10**9)", "MemoryError"),
])
def test_namespace_contains_code_that_skips_the_gate(body, error):
    obj = instantiate(reward(body + "\nreturn 0.0, {}"), check=False)
    z = np.zeros(19, np.float32)
    with pytest.raises(Exception) as exc:
        obj.compute(z, z, z[:2], None, z, 0.0, 0.0)
    assert type(exc.value).__name__ == error


def test_imports_bind_the_curated_namespaces():
    obj = instantiate(reward("import numpy as np\nimport math\nself.np, self.math = np, math\nreturn 0.0, {}"))
    z = np.zeros(3)
    obj.compute(z, z, z, None, z, 0.0, 0.0)
    assert obj.np is not np and not hasattr(obj.np, "load") and hasattr(obj.np, "tanh")
    assert obj.math is not __import__("math") and not hasattr(obj.math, "sys")


# -- the validation run (separate limited process) ---------------------------------------------

VALIDATION_ATTACKS = {
    "infinite loop": (reward("while True:\n    x = 1"), "past its limit"),
    "loop that catches Exception": (reward("while True:\n    try:\n        x = 1\n    except Exception:\n"
                                           "        pass"), "past its limit"),
    "hang inside one C call": (reward("x = sum(range(10 ** 11))\nreturn 0.0, {}"), "limit"),
    "huge integer power": (reward("x = 10 ** (10 ** 9)\nreturn 0.0, {}"), "limit"),
    "memory bomb (list)": (reward("x = [0] * (10 ** 9)\nreturn 0.0, {}"), "memory"),
    "memory bomb (numpy)": (reward("import numpy as np\nx = np.ones((10 ** 5, 10 ** 5))\nreturn 0.0, {}"),
                            "memory"),
    "memory bomb (outer)": (reward("import numpy as np\na = np.arange(10 ** 6)\nx = np.outer(a, a)\n"
                                   "return 0.0, {}"), "memory"),
    "huge output (components)": (reward("return 0.0, {str(i): 0.0 for i in range(10 ** 5)}"), "components"),
    "huge output (string)": (reward("return 0.0, {'x' * 10 ** 7: 0.0}"), "component names"),
    "NaN": (reward("return float('nan'), {}"), "not finite"),
    "inf component": (reward("return 0.0, {'a': float('inf')}"), "not finite"),
    "numpy NaN": (reward("import numpy as np\nreturn float(np.log(-1.0)), {}"), "not finite"),
    "not a tuple": (reward("return 1.0"), "must return (float, dict)"),
    "string reward": (reward("return 'high', {}"), "must be a number"),
    "list components": (reward("return 1.0, [1.0]"), "must be a dict"),
    "string component": (reward("return 1.0, {'a': 'b'}"), "must be a number"),
    "array reward": (reward("return s1, {}"), "must be a number"),
    "unstable keys": (reward("self._n += 1\nreturn 0.0, {'k' + str(self._n): 1.0}", init="self._n = 0"),
                      "changed between calls"),
    "exception": (reward("return 1.0 / 0.0, {}"), "ZeroDivisionError"),
    "recursion": (reward("return self.compute(s1, s2, a2, victory_status, s_o, reward_adv, reward_opp)"),
                  "RecursionError"),
    "init needs arguments": ("class RewardCalculator:\n    def __init__(self, x):\n        pass\n"
                             "    def compute(self, *a):\n        return 0.0, {}\n", "while loading"),
    "exit from the code": (reward("raise SystemExit(0)"), ""),
}


@pytest.mark.parametrize("name", sorted(VALIDATION_ATTACKS))
def test_validation_stops_attack(name):
    src, needle = VALIDATION_ATTACKS[name]
    verdict = validate_source(src, transitions(), timeout_s=3.0, memory_mb=512, call_timeout_s=0.5)
    assert not verdict.ok
    assert needle in verdict.error, verdict.error
    assert verdict.wall_s < 25


def test_validation_accepts_good_code_and_reports():
    verdict = validate_source(GOOD, transitions(), timeout_s=10)
    assert verdict.ok, verdict.error
    assert verdict.components == ["approach", "terminal"]
    assert verdict.calls == 24 and verdict.mean_call_us > 0


# -- the training-time guard -------------------------------------------------------------------


def test_guard_stops_exception_on_the_10000th_call():
    src = reward("self._n += 1\nif self._n == 10000:\n    raise ValueError('boom')\nreturn 1.0, {'a': 1.0}",
                 init="self._n = 0")
    g = GuardedReward(instantiate(src), label="cand")
    z = np.zeros(4, np.float32)
    for _ in range(9999):
        assert g.compute(z, z, z, None, z, 0.0, 0.0) == (1.0, {"a": 1.0})
    with pytest.raises(RewardCodeError, match=r'cand: compute call 10000 raised "ValueError: boom"'):
        g.compute(z, z, z, None, z, 0.0, 0.0)
    g.close()


def test_guard_stops_a_hang_with_its_timer():
    src = reward("while True:\n    try:\n        x = 1\n    except Exception:\n        pass")
    g = GuardedReward(instantiate(src), label="hang", call_timeout_s=0.2)
    z = np.zeros(4, np.float32)
    with pytest.raises(RewardCodeError, match="ran past its limit of 0.2 s"):
        g.compute(z, z, z, None, z, 0.0, 0.0)
    g.close()


@pytest.mark.parametrize("ret,needle", [("float('nan'), {}", "not finite"), ("1.0, {'a': float('inf')}", "not finite"),
                                        ("None", "must return"), ("1.0, {1: 2.0}", "component names")])
def test_guard_stops_bad_values(ret, needle):
    g = GuardedReward(instantiate(reward(f"return {ret}")))
    z = np.zeros(4, np.float32)
    with pytest.raises(RewardCodeError, match=needle):
        g.compute(z, z, z, None, z, 0.0, 0.0)


def test_guard_passes_context_and_converts_numpy_values():
    g = GuardedReward(instantiate(reward("import numpy as np\nreturn np.float32(self.context), "
                                         "{'a': np.float64(2.0)}")))
    g.context = 3.0
    z = np.zeros(4, np.float32)
    assert g.compute(z, z, z, None, z, 0.0, 0.0) == (3.0, {"a": 2.0})


# -- file:PATH rewards -------------------------------------------------------------------------


def test_file_rewards_go_through_the_safety_path(tmp_path):
    import arcs.methods  # noqa: F401  (installs the loader, as the CLI does)
    from arcs.train.attacker_env import EnvSpec

    good, bad = tmp_path / "good.py", tmp_path / "bad.py"
    good.write_text(GOOD)
    bad.write_text(GATE_ATTACKS["dunder traversal"])
    env = EnvSpec("pass2d", reward=f"file:{good}").make(seed=0)
    assert isinstance(env.reward_fn, WorkerReward)  # the code runs in the sandbox worker
    env.reset(seed=0)
    _, r, *_ = env.step(np.zeros(2, np.float32))
    assert isinstance(r, float)
    env.close()
    with pytest.raises(RewardRejected, match="starting with .__. are not allowed"):
        EnvSpec("pass2d", reward=f"file:{bad}").make(seed=0)
