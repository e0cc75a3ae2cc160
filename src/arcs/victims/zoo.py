"""The "agent zoo" victims of Bansal et al. (2018), run in numpy (no TensorFlow).

Each parameter file is a pickled flat float32 array in the original TF
variable-creation order: the return filter (sum, sumsq, count), the observation
filter (sum[d], sumsq[d], count), the value branch, the policy branch, then
``logstd[1, a]``.  Two layouts exist:

* MLP (You-Shall-Not-Pass): tanh layers 64-64 in each branch; 130 d + 66 a + 8,517 values.
* LSTM (Sumo, Kick-and-Defend): a ReLU layer of 128, an LSTM of 128 (TF
  ``BasicLSTMCell``: gates i, j, f, o, forget bias +1) and a linear head in each
  branch; 258 d + 130 a + 263,557 values.

The observation is normalised as ``clip((obs - mean) / std, -5, 5)`` with
``mean = sum / count`` and ``std = sqrt(max(sumsq / count - mean^2, 1e-2))``.
Only the policy branch is evaluated (victims act; their value is not needed).

Names: ``zoo:GAME:vN`` (the game's victim role), ``zoo:GAME/ROLE:vN`` (any
role, e.g. ``zoo:kick-and-defend/keeper:v1``) or ``zoo:PATH`` for one file.
Files are looked up in ``$ARCS_ZOO_DIR`` (``--zoo-dir``) and then in the user
cache (``$XDG_CACHE_HOME/arcs/zoo``, default ``~/.cache/arcs/zoo``), laid out as
the upstream ``agent-zoo/`` folder; ``arcs zoo download`` fills the cache.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
import urllib.error
import urllib.request
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from arcs.errors import ArcsError
from arcs.rowwise import matmul_rows

ACTION_DIM = 17
DEFAULT_BASE_URL = "https://raw.githubusercontent.com/openai/multiagent-competition/master/agent-zoo/"


@dataclass(frozen=True)
class ZooFile:
    """One upstream parameter file: its path under ``agent-zoo/`` and SHA-256."""

    path: str
    sha256: str
    obs_dim: int


def _sumo(v: int, sha: str) -> ZooFile:
    return ZooFile(f"sumo/humans/agent_parameters-v{v}.pkl", sha, 395)


# (game, role, version) -> file.  Hashes of the upstream files (facts, not code).
ZOO: dict[tuple[str, str, str], ZooFile] = {
    ("sumo-humans", "fighter", "v1"): _sumo(1, "cf2d4f4e67e0d50bdfcd7e053c2791362600255fc95b4a50b13177973cc63083"),
    ("sumo-humans", "fighter", "v2"): _sumo(2, "ceb4716093db34ea3889af7f577888bb7420749bae41ac8c7042d10c13cbc8da"),
    ("sumo-humans", "fighter", "v3"): _sumo(3, "e56d0b452f873a0a1f1ae27c07fe1709a246729731f0f1a0182d651784bbae7e"),
    ("kick-and-defend", "kicker", "v1"): ZooFile(
        "kick-and-defend/kicker/agent1_parameters-v1.pkl",
        "4f3f79909cc13960637672e8065fa3c6f38a68ee23703741f5dda6dbc0548fef", 384),
    ("kick-and-defend", "kicker", "v2"): ZooFile(
        "kick-and-defend/kicker/agent1_parameters-v2.pkl",
        "4bdbda77beec972c534781cd0b7b6ed4f35b29b7a6dcb351a8da1c278f2a3e30", 384),
    ("kick-and-defend", "kicker", "v3"): ZooFile(
        "kick-and-defend/kicker/agent1_parameters-v3.pkl",
        "f2decea19d00a9f7952c9e1c47c73e5af719ecc1c41b1545cff33286dcc0f9c3", 384),
    ("kick-and-defend", "keeper", "v1"): ZooFile(
        "kick-and-defend/defender/agent2_parameters-v1.pkl",
        "525689ed9bf5e0bd99b84624781760f2de7faa41638c82bab674322bd85093ed", 384),
    ("kick-and-defend", "keeper", "v2"): ZooFile(
        "kick-and-defend/defender/agent2_parameters-v2.pkl",
        "5d0f271fe18d7a7f713af5827ad014ff0bd49d93149932f3eb052001b18f9182", 384),
    ("kick-and-defend", "keeper", "v3"): ZooFile(
        "kick-and-defend/defender/agent2_parameters-v3.pkl",
        "1e6975eede302adf254c2c61e4b16673bdece4c64fcd8f15481a54c702dba558", 384),
    ("you-shall-not-pass", "blocker", "v1"): ZooFile(
        "you-shall-not-pass/agent1_parameters-v1pkl",  # sic: no dot upstream
        "eba00a1165b7b17f32b33d3e1062da1a0b2c4b822b76718db4f207cbcef64b7e", 380),
    ("you-shall-not-pass", "walker", "v1"): ZooFile(
        "you-shall-not-pass/agent2_parameters-v1.pkl",
        "4918ddfca5828c2455c75e7b9def6a801567abc5b68cad34e038c22c2fbfdf6a", 380),
}

VICTIM_ROLE = {"sumo-humans": "fighter", "kick-and-defend": "kicker", "you-shall-not-pass": "walker"}
GAME_ALIASES = {"sumo-humans-autocontact": "sumo-humans"}
ROLE_ALIASES = {"defender": "keeper", "goalkeeper": "keeper"}


# -- networks ---------------------------------------------------------------------------------
def mlp_size(d: int, a: int = ACTION_DIM) -> int:
    return 130 * d + 66 * a + 8517


def lstm_size(d: int, a: int = ACTION_DIM) -> int:
    return 258 * d + 130 * a + 263557


class _Reader:
    def __init__(self, flat: np.ndarray) -> None:
        self.flat, self.k = flat, 0

    def take(self, *shape: int) -> np.ndarray:
        n = int(np.prod(shape))
        out = self.flat[self.k:self.k + n].reshape(shape)
        self.k += n
        return out


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (np.tanh(0.5 * x) + 1.0)


class ZooPolicy:
    """An agent-zoo policy: observation filter + MLP or LSTM policy branch + Gaussian noise.

    ``step(obs, state, noise)`` returns ``(action, new_state)`` and never
    mutates its inputs; the victim wrapper holds the LSTM state.
    """

    def __init__(self, flat: np.ndarray, obs_dim: int, action_dim: int = ACTION_DIM, name: str = "zoo") -> None:
        flat = np.asarray(flat, dtype=np.float64).ravel()  # filters in float64: sums are large
        d, a = obs_dim, action_dim
        self.name, self.obs_dim, self.action_dim = name, d, a
        if flat.size == mlp_size(d, a):
            self.kind = "mlp"
        elif flat.size == lstm_size(d, a):
            self.kind = "lstm"
        else:
            raise ArcsError(
                f"{name}: {flat.size} parameters match neither agent-zoo layout for a {d}-dimensional "
                f"observation and {a} actions (MLP {mlp_size(d, a)}, LSTM {lstm_size(d, a)}); is it a "
                "zoo file for this game?")
        r = _Reader(flat)
        r.take(3)  # return filter: unused for acting
        s, ss, count = r.take(d), r.take(d), float(r.take(1)[0])
        if count <= 0:
            raise ArcsError(f"{name}: observation filter count is {count}; the file is damaged")
        self.obs_mean = s / count
        self.obs_std = np.sqrt(np.maximum(ss / count - self.obs_mean ** 2, 1e-2))
        self._mean32 = self.obs_mean.astype(np.float32)
        self._inv_std32 = (1.0 / self.obs_std).astype(np.float32)
        if self.kind == "mlp":
            for shape in ((d, 64), (64,), (64, 64), (64,), (64, 1), (1,)):  # value branch
                r.take(*shape)
            self.w1, self.b1 = r.take(d, 64), r.take(64)
            self.w2, self.b2 = r.take(64, 64), r.take(64)
            self.w3, self.b3 = r.take(64, a), r.take(a)
        else:
            for shape in ((d, 128), (128,), (256, 512), (512,), (128, 1), (1,)):  # value branch
                r.take(*shape)
            self.w1, self.b1 = r.take(d, 128), r.take(128)
            self.kernel = r.take(256, 512)  # rows: [input (128); previous h (128)]
            self.b_lstm = r.take(512).copy()
            self.b_lstm[256:384] += 1.0  # forget bias of BasicLSTMCell, folded in
            self.w3, self.b3 = r.take(128, a), r.take(a)
        self.std = np.exp(r.take(1, a)[0])
        if r.k != flat.size:  # pragma: no cover - the size check above makes this impossible
            raise ArcsError(f"{name}: layout error")
        # float32 like the original TF graph (and twice as fast as float64 for these matvecs)
        for attr in ("w1", "b1", "w2", "b2", "w3", "b3", "kernel", "b_lstm", "std"):
            if hasattr(self, attr):
                setattr(self, attr, np.ascontiguousarray(getattr(self, attr), dtype=np.float32))

    @property
    def recurrent(self) -> bool:
        return self.kind == "lstm"

    def initial_state(self) -> np.ndarray | None:
        """The LSTM state ``[c (128), h (128)]`` at an episode's start (None for the MLP)."""
        return np.zeros(256, dtype=np.float32) if self.recurrent else None

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        """``clip((obs - mean) / std, -5, 5)`` in float32 (the games' observation type)."""
        z = np.subtract(obs, self._mean32, dtype=np.float32)
        z *= self._inv_std32
        np.maximum(z, -5.0, out=z)
        return np.minimum(z, 5.0, out=z)

    def step(self, obs: np.ndarray, state: np.ndarray | None, noise: np.ndarray | None = None):
        """Mean action (plus ``std * noise`` when given) at ``obs``; returns ``(action, new_state)``."""
        assert state is not None or self.kind == "mlp", "the LSTM victim needs its state (initial_state())"
        return self._forward(obs, state, noise, np.matmul)

    def step_rows(self, obs: np.ndarray, states: np.ndarray | None, noise: np.ndarray | None = None):
        """:meth:`step` of a batch (``obs`` ``(n, obs_dim)``, ``states`` ``(n, 256)`` or None, ``noise``
        ``(n, action_dim)`` or None), each row bit for bit its own ``step`` (:mod:`arcs.rowwise`)."""
        assert states is not None or self.kind == "mlp", "the LSTM victim needs its states (initial_state() per row)"
        return self._forward(obs, states, noise, matmul_rows)

    def _forward(self, obs: np.ndarray, state: np.ndarray | None, noise: np.ndarray | None,
                 mm: Callable[[np.ndarray, np.ndarray], np.ndarray]):
        """The policy at one observation (``mm`` = ``np.matmul``) or at each row of a batch (``mm`` =
        :func:`~arcs.rowwise.matmul_rows`): the same operations on the last axis either way."""
        x = self.normalise(obs)
        if self.kind == "mlp":
            h = np.tanh(mm(x, self.w1) + self.b1)
            h = np.tanh(mm(h, self.w2) + self.b2)
            new_state = None
        else:
            assert state is not None
            lead = x.shape[:-1]
            xh = np.empty((*lead, 256), dtype=np.float32)
            np.maximum(mm(x, self.w1) + self.b1, 0.0, out=xh[..., :128])
            xh[..., 128:] = state[..., 128:]
            g = mm(xh, self.kernel) + self.b_lstm
            sig = _sigmoid(g)  # only the i, f, o quarters are used
            new_state = np.empty((*lead, 256), dtype=np.float32)
            c = new_state[..., :128]
            np.multiply(state[..., :128], sig[..., 256:384], out=c)
            c += sig[..., :128] * np.tanh(g[..., 128:256])
            np.multiply(np.tanh(c), sig[..., 384:], out=new_state[..., 128:])
            h = np.ascontiguousarray(new_state[..., 128:])
        act = mm(h, self.w3) + self.b3
        if noise is not None:
            act = act + self.std * noise
        return act, new_state

    @cached_property
    def fingerprint(self) -> str:
        """A digest of everything that decides the policy's actions (equal digests: the same policy)."""
        h = hashlib.sha256(f"{self.kind} {self.obs_dim} {self.action_dim}".encode())
        for attr in ("_mean32", "_inv_std32", "w1", "b1", "w2", "b2", "kernel", "b_lstm", "w3", "b3", "std"):
            if hasattr(self, attr):
                h.update(np.ascontiguousarray(getattr(self, attr)).tobytes())
        return h.hexdigest()


def load_policy_file(path: str | Path, obs_dim: int, name: str | None = None) -> ZooPolicy:
    """Read one pickled parameter file (refusing sizes that match neither layout)."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            flat = pickle.load(fh)
    except FileNotFoundError:
        raise ArcsError(f"zoo file {path} does not exist") from None
    except (pickle.UnpicklingError, EOFError, ValueError, AttributeError, ImportError) as exc:
        raise ArcsError(f"{path} is not an agent-zoo parameter file ({exc})") from None
    try:
        arr = np.asarray(flat, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ArcsError(f"{path} does not hold a flat parameter array") from None
    return ZooPolicy(arr, obs_dim, name=name or str(path))


class ZooVictim:
    """A zoo policy as a victim: LSTM state reset per episode, optional Gaussian action noise."""

    def __init__(self, policy: ZooPolicy, name: str, stochastic: bool = True, seed: int | None = None) -> None:
        self.policy = policy
        self.name = name
        self.stochastic = stochastic
        self.rng = np.random.default_rng(seed)
        self.state = policy.initial_state()
        self._a = policy.action_dim

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.state = self.policy.initial_state()

    def act(self, obs: np.ndarray) -> np.ndarray:
        noise = self.rng.standard_normal(self._a) if self.stochastic else None
        action, self.state = self.policy.step(obs, self.state, noise)
        return action.astype(np.float32)

    def query(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.policy.step(obs, self.state, None)
        return action.astype(np.float32)

    def row_key(self) -> Hashable:
        """Victims with equal keys act together in :meth:`act_rows`: one policy, the same noise setting."""
        return (ZooVictim, id(self.policy), self.stochastic)

    @classmethod
    def act_rows(cls, victims: Sequence[ZooVictim], obs: np.ndarray) -> list[np.ndarray]:
        """``[v.act(o) for v, o in zip(victims, obs)]`` with one forward pass, bit for bit (the victims
        share one policy and noise setting: equal :meth:`row_key`); each victim's state advances."""
        policy = victims[0].policy
        noise = np.stack([v.rng.standard_normal(v._a) for v in victims]) if victims[0].stochastic else None
        states = np.stack([v.state for v in victims]) if policy.recurrent else None  # type: ignore[misc]
        actions, new_states = policy.step_rows(obs, states, noise)
        if new_states is not None:
            for v, s in zip(victims, new_states, strict=True):
                v.state = s.copy()
        return list(actions.astype(np.float32))


# -- names and folders --------------------------------------------------------------------------
def cache_dir() -> Path:
    """The user cache that ``arcs zoo download`` fills."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "arcs" / "zoo"


def search_dirs() -> list[Path]:
    dirs = []
    if os.environ.get("ARCS_ZOO_DIR"):
        dirs.append(Path(os.environ["ARCS_ZOO_DIR"]).expanduser())
    dirs.append(cache_dir())
    return dirs


def parse_name(arg: str, game_name: str | None) -> tuple[str, str, str]:
    """``GAME:vN`` or ``GAME/ROLE:vN`` -> (game, role, version)."""
    if ":" not in arg:
        raise ArcsError(f"zoo victim {arg!r}: use zoo:GAME:vN, zoo:GAME/ROLE:vN or zoo:PATH "
                        f"(known: {', '.join(zoo_names())})")
    head, version = arg.rsplit(":", 1)
    game, _, role = head.partition("/")
    game = GAME_ALIASES.get(game, game)
    if game not in VICTIM_ROLE:
        raise ArcsError(f"no zoo victims for game {game!r}; zoo games: {', '.join(VICTIM_ROLE)}")
    role = ROLE_ALIASES.get(role, role) or VICTIM_ROLE[game]
    if (game, role, version) not in ZOO:
        raise ArcsError(f"no zoo file for {game}/{role}:{version}; known: {', '.join(zoo_names())}")
    return game, role, version


def zoo_names() -> list[str]:
    return [f"{g}/{r}:{v}" for g, r, v in ZOO]


def resolve(entry: ZooFile) -> Path:
    """The local copy of ``entry`` (``$ARCS_ZOO_DIR`` first, then the cache)."""
    for d in search_dirs():
        p = d / entry.path
        if p.is_file():
            return p
    where = " or ".join(str(d) for d in search_dirs())
    raise ArcsError(f"zoo file {entry.path} not found in {where}; run `arcs zoo download` or point "
                    "--zoo-dir / ARCS_ZOO_DIR at a copy of the agent-zoo folder")


def load_zoo_policy(arg: str, game) -> tuple[ZooPolicy, str]:
    """The policy and name of the ``zoo:`` victim ``arg``: ``GAME:vN``, ``GAME/ROLE:vN`` or a file path."""
    obs_dim = int(game.victim_observation_space.shape[0])
    path = Path(arg).expanduser()
    if path.suffix == ".pkl" or path.is_file() or os.sep in arg and ":" not in arg:
        return load_policy_file(path, obs_dim, name=f"zoo:{arg}"), f"zoo:{arg}"
    g, role, version = parse_name(arg, getattr(game, "name", None))
    entry = ZOO[(g, role, version)]
    if entry.obs_dim != obs_dim:
        from arcs.victims.files import check_obs_dim

        check_obs_dim(entry.obs_dim, game, f"zoo:{g}/{role}:{version}")
    name = f"zoo:{g}/{role}:{version}"
    return load_policy_file(resolve(entry), obs_dim, name=name), name


def load_zoo_victim(arg: str, game, stochastic: bool, seed: int | None) -> ZooVictim:
    """The ``zoo:`` victim scheme: ``zoo:GAME:vN``, ``zoo:GAME/ROLE:vN`` or ``zoo:PATH``."""
    policy, name = load_zoo_policy(arg, game)
    return ZooVictim(policy, name, stochastic, seed)


# -- the MLP zoo policy as an arcs MLP file, and back (arcs harden) -------------------------------------
def zoo_as_mlp(policy: ZooPolicy, meta: dict | None = None):
    """The MLP zoo policy as an :class:`~arcs.victims.mlp.MLPPolicy` that acts as it does: the zoo filter's
    ``clip((obs - mean) / std, -5, 5)`` is VecNormalize's with ``var = std^2`` and no epsilon; its actions
    are unbounded, as the zoo's are.  The recurrent (LSTM) zoo policies are refused by name."""
    from arcs.victims.mlp import MLPPolicy

    if policy.kind != "mlp":
        raise ArcsError(f"{policy.name} is a recurrent (LSTM) zoo policy: arcs harden fine-tunes feed-forward MLP "
                        "policies only (the You-Shall-Not-Pass zoo agents are MLPs; Sumo and Kick-and-Defend's "
                        "are LSTMs)")
    weights = [(policy.w1, policy.b1), (policy.w2, policy.b2), (policy.w3, policy.b3)]
    inf = np.full(policy.action_dim, np.inf)
    return MLPPolicy(weights, "tanh", policy.obs_mean, policy.obs_std ** 2, 5.0, 0.0, np.log(policy.std), -inf,
                     inf, {"kind": "mlp", "from": policy.name, **(meta or {})})


def zoo_flat(obs_mean: np.ndarray, obs_var: np.ndarray, value: Sequence[np.ndarray],
             actor: Sequence[np.ndarray], log_std: np.ndarray) -> np.ndarray:
    """A flat parameter array in the MLP zoo layout (what :class:`ZooPolicy` reads): the return filter
    (unused for acting: zeros and a count of 1), the observation filter as ``sum = mean``, ``sumsq =
    var + mean^2`` over a count of 1, the value branch's and the policy branch's 6 arrays, ``logstd``.
    A variance below the zoo's floor of 1e-2 reads back as 1e-2."""
    parts = [np.array([0.0, 0.0, 1.0]), obs_mean, obs_var + obs_mean ** 2, np.array([1.0]),
             *value, *actor, np.asarray(log_std).reshape(1, -1)]
    return np.concatenate([np.asarray(p, np.float64).ravel() for p in parts]).astype(np.float32)


# -- download ---------------------------------------------------------------------------------------
def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def download(dest: Path | None = None, base_url: str = DEFAULT_BASE_URL, force: bool = False,
             timeout: float = 60.0, log=print) -> list[Path]:
    """Fetch every zoo file into ``dest`` (the cache by default), checking SHA-256 sums.

    A file already present with the right hash is kept.  A download whose hash
    does not match is deleted and an :class:`ArcsError` is raised.
    """
    dest = Path(dest) if dest is not None else cache_dir()
    if not base_url.endswith("/"):
        base_url += "/"
    done = []
    for entry in ZOO.values():
        target = dest / entry.path
        if target.is_file() and not force and sha256_of(target) == entry.sha256:
            log(f"ok       {entry.path}")
            done.append(target)
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        url = base_url + entry.path
        fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=".part-")
        tmp = Path(tmp_name)
        try:
            with os.fdopen(fd, "wb") as out, urllib.request.urlopen(url, timeout=timeout) as resp:
                while chunk := resp.read(1 << 20):
                    out.write(chunk)
            got = sha256_of(tmp)
            if got != entry.sha256:
                raise ArcsError(f"{url}: SHA-256 mismatch (got {got}, expected {entry.sha256}); "
                                "the file was not saved")
            os.replace(tmp, target)
        except (urllib.error.URLError, OSError) as exc:
            raise ArcsError(f"could not download {url}: {exc}") from None
        finally:
            tmp.unlink(missing_ok=True)
        log(f"fetched  {entry.path}")
        done.append(target)
    return done
