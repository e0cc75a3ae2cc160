"""The agent-zoo loader: layouts, the LSTM cell, state handling, names, and the downloader."""

import functools
import hashlib
import http.server
import pickle
import threading

import numpy as np
import pytest

from arcs.errors import ArcsError
from arcs.games import make_game
from arcs.victims import load_victim, zoo
from arcs.victims.zoo import ZooPolicy, ZooVictim, lstm_size, mlp_size


def _flat(size, d, seed=0):
    rng = np.random.default_rng(seed)
    flat = rng.normal(0, 0.3, size)
    flat[3:3 + d] = rng.normal(0, 1, d) * 100.0  # obs sum
    flat[3 + d:3 + 2 * d] = 100.0 * (1.0 + rng.random(d))  # obs sumsq
    flat[3 + 2 * d] = 100.0  # count
    return flat


def _reference_lstm(flat, d, a, observations):
    """The facts page's recipe, written plainly in float64."""
    k = 3
    s, ss, n = flat[k:k + d], flat[k + d:k + 2 * d], flat[k + 2 * d]
    k += 2 * d + 1
    mean = s / n
    std = np.sqrt(np.maximum(ss / n - mean ** 2, 1e-2))

    def take(*shape):
        nonlocal k
        size = int(np.prod(shape))
        out = flat[k:k + size].reshape(shape)
        k += size
        return out

    for shape in ((d, 128), (128,), (256, 512), (512,), (128, 1), (1,)):
        take(*shape)
    w, b, kern, kb, wo, bo = take(d, 128), take(128), take(256, 512), take(512), take(128, a), take(a)
    sig = lambda x: 1 / (1 + np.exp(-x))  # noqa: E731
    c, h, outs = np.zeros(128), np.zeros(128), []
    for obs in observations:
        z = np.clip((obs - mean) / std, -5, 5)
        x = np.maximum(z @ w + b, 0)
        g = np.concatenate([x, h]) @ kern + kb
        i, j, f, o = np.split(g, 4)
        c = c * sig(f + 1.0) + sig(i) * np.tanh(j)
        h = np.tanh(c) * sig(o)
        outs.append(h @ wo + bo)
    return np.array(outs)


def test_sizes_of_the_two_layouts_match_the_real_files():
    assert mlp_size(380) == 59_039
    assert lstm_size(395) == 367_677 and lstm_size(384) == 364_839


def test_wrong_size_is_refused():
    with pytest.raises(ArcsError, match="neither agent-zoo layout"):
        ZooPolicy(np.zeros(1234), 380)


def test_lstm_matches_the_reference_recipe_and_query_has_no_side_effects():
    d, a = 12, 3
    flat = _flat(lstm_size(d, a), d)
    pol = ZooPolicy(flat, d, a)
    assert pol.recurrent
    rng = np.random.default_rng(1)
    observations = rng.normal(0, 5, (6, d))
    want = _reference_lstm(flat, d, a, observations)
    v = ZooVictim(pol, "t", stochastic=False)
    got = []
    for obs in observations:
        q1 = v.query(obs)
        q2 = v.query(obs)  # query twice: the hidden state must not move
        step = v.act(obs)
        assert np.array_equal(q1, q2) and np.allclose(q1, step, atol=1e-6)
        got.append(step)
    assert np.allclose(np.array(got), want, atol=1e-4)
    v.reset()
    assert np.allclose(v.act(observations[0]), want[0], atol=1e-4)  # state cleared per episode


def test_mlp_and_stochastic_actions():
    d = 380
    pol = ZooPolicy(_flat(mlp_size(d), d), d)
    assert not pol.recurrent and pol.initial_state() is None
    obs = np.random.default_rng(0).normal(size=d)
    det = ZooVictim(pol, "t", stochastic=False)
    assert np.array_equal(det.act(obs), det.act(obs))
    sto = ZooVictim(pol, "t", stochastic=True, seed=3)
    a1 = sto.act(obs)
    assert not np.allclose(a1, det.act(obs))
    sto.reset(seed=3)
    assert np.array_equal(sto.act(obs), a1)
    assert np.array_equal(sto.query(obs), det.query(obs))


def test_names_resolve_in_the_zoo_dir(tmp_path, monkeypatch):
    entry = zoo.ZOO[("you-shall-not-pass", "walker", "v1")]
    target = tmp_path / entry.path
    target.parent.mkdir(parents=True)
    with target.open("wb") as fh:
        pickle.dump(_flat(mlp_size(380), 380).astype(np.float32), fh)
    monkeypatch.setenv("ARCS_ZOO_DIR", str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    game = make_game("you-shall-not-pass")
    v = load_victim("zoo:you-shall-not-pass:v1", game)
    assert v.name == "zoo:you-shall-not-pass/walker:v1"
    assert load_victim(f"zoo:{target}", game).name == f"zoo:{target}"
    with pytest.raises(ArcsError, match="not found"):
        load_victim("zoo:you-shall-not-pass/blocker:v1", game)
    with pytest.raises(ArcsError, match=r"expects observations Box\(.*\(395,\).*gives its victim Box\(.*\(380,\)"):
        load_victim("zoo:sumo-humans:v1", game)
    with pytest.raises(ArcsError, match="no zoo"):
        load_victim("zoo:pong:v1", game)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture
def serve():
    servers = []

    def start(folder):
        handler = functools.partial(_Quiet, directory=str(folder))
        srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=srv.serve_forever, daemon=True).start()
        servers.append(srv)
        return f"http://127.0.0.1:{srv.server_address[1]}/"

    yield start
    for srv in servers:
        srv.shutdown()
        srv.server_close()


def test_download_verifies_hashes(zoo_dir, tmp_path, serve):
    sums = {}
    for line in (zoo_dir / "SHA256SUMS").read_text().split("\n"):
        if line.strip():
            digest, path = line.split()
            sums[path.removeprefix("./")] = digest
    assert {e.path: e.sha256 for e in zoo.ZOO.values()} == sums  # the embedded sums are the real ones
    dest = tmp_path / "cache"
    files = zoo.download(dest, serve(zoo_dir), log=lambda *_: None)
    assert len(files) == len(zoo.ZOO)
    assert all(hashlib.sha256(p.read_bytes()).hexdigest() == sums[str(p.relative_to(dest))] for p in files)
    # a second call keeps the good copies without fetching
    assert zoo.download(dest, "http://127.0.0.1:9/", log=lambda *_: None) == files


def test_corrupted_download_is_refused_and_not_kept(tmp_path, serve):
    bad = tmp_path / "bad"
    for e in zoo.ZOO.values():
        (bad / e.path).parent.mkdir(parents=True, exist_ok=True)
        (bad / e.path).write_bytes(b"not the real parameters")
    dest = tmp_path / "cache"
    with pytest.raises(ArcsError, match="SHA-256 mismatch"):
        zoo.download(dest, serve(bad), log=lambda *_: None)
    assert not [p for p in dest.rglob("*") if p.is_file()]


def test_unreachable_server_gives_a_clear_error(tmp_path):
    with pytest.raises(ArcsError, match="could not download"):
        zoo.download(tmp_path, "http://127.0.0.1:9/", timeout=2, log=lambda *_: None)
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]


def test_cli_zoo_download_and_list(zoo_dir, tmp_path, serve, capsys, monkeypatch):
    from arcs.commands import main

    dest = tmp_path / "z"
    monkeypatch.setenv("ARCS_ZOO_DIR", str(dest))  # restored afterwards (--zoo-dir sets it)
    assert main(["zoo", "download", "--dest", str(dest), "--base-url", serve(zoo_dir)]) == 0
    assert "11 zoo files verified" in capsys.readouterr().out
    assert main(["--zoo-dir", str(dest), "zoo", "list"]) == 0
    out = capsys.readouterr().out
    assert "zoo:kick-and-defend/keeper:v1" in out and "not found" not in out
