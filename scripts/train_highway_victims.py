"""Train the learned highway victims (DQN) and ship them as small Q-network files.

For each scenario a DQN (stable-baselines3, MLP 128-128) drives the victim car
against a *benign* car in the attacker slot (IDM/MOBIL), on the victim's own
game reward (0.05*speed/20 per step, +1 success, -1 failure).  The online
Q-network is exported to ``src/arcs/victims/data/highway-SCENARIO-dqn.npz``
(the MLP victim file format, ``meta.kind = "qnet"``) together with the
victim's measured success rate against the idle (zero), random and benign
attackers.

Training runs in chunks with a checkpoint (model and replay buffer) after each, so a
killed run resumes; after each chunk the greedy policy is scored against the benign car
on selection seeds (20,000+), and the best checkpoint is exported and then measured on
the reporting seeds (10,000+).

    python scripts/train_highway_victims.py                 # all three, up to 150k steps each
    python scripts/train_highway_victims.py --games highway-exit --steps 200000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from arcs.evaluation.evaluate import evaluate
from arcs.evaluation.references import reference_policy, reference_spec
from arcs.games import make_game
from arcs.games.base import Outcome
from arcs.train.attacker_env import EnvSpec
from arcs.victims.qnet import export_dqn

DATA = Path(__file__).resolve().parents[1] / "src" / "arcs" / "victims" / "data"
GAMES = ("highway-merge", "highway-exit", "highway-cutin")


class VictimSeat(gym.Env):
    """The game from the victim's seat, a benign IDM car in the attacker's slot."""

    def __init__(self, game_name: str) -> None:
        self.game = make_game(game_name, attacker_driver="idm")
        self.observation_space = self.game.victim_observation_space
        self.action_space = self.game.victim_action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        obs, _ = self.game.reset(seed=seed)
        return obs, {}

    def step(self, action):
        r = self.game.step(int(action), 0)
        return r.victim_obs, r.victim_reward, r.done, False, {"outcome": r.outcome}


def measure(game_name: str, victim: str, episodes: int, seed: int) -> dict:
    """The victim's success (victim wins) against the zero, random and benign attackers."""
    spec = EnvSpec(game=game_name, victim=victim, reward="game")
    out = {}
    for name in ("zero", "random", "benign"):
        sp = reference_spec(name, spec)
        r = evaluate(sp, reference_policy(name, sp), episodes, seed=seed, parallel=8)
        out[name] = {"victim_win_rate": r.victim_wins / r.episodes, "attack_success": r.success.value,
                     "attacker_crashes": r.attacker_crashes, "episodes": r.episodes, "reasons": r.reasons}
    return out


def selection_rate(model, game_name: str, episodes: int, seed: int) -> float:
    """The greedy policy's win rate against the benign car on selection seeds (not the reported ones)."""
    env = VictimSeat(game_name)
    wins = 0
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, done, _, info = env.step(action)
        wins += info["outcome"] == Outcome.VICTIM_WIN
    return wins / episodes


def _benign_rate(path: Path) -> float:
    """The shipped victim's measured win rate against the benign car (-1 when there is none)."""
    from arcs.victims.mlp import MLPPolicy

    if not path.is_file():
        return -1.0
    m = MLPPolicy.load(path).meta.get("measured_against", {}).get("benign")
    return float(m["victim_win_rate"]) if m else -1.0


def train_one(game_name: str, steps: int, seed: int, episodes: int, out: Path, chunk: int,
              select_episodes: int, target: float, gamma: float = 0.95) -> Path:
    """Train (or resume) one scenario's DQN in chunks, keep the best checkpoint by selection rate, export it.

    ``out/GAME/`` holds the latest model and replay buffer, the best model and ``progress.json``;
    a killed run resumes from its last finished chunk.  Training stops at ``steps`` or once the
    selection rate (benign car, seeds 20,000+) reaches ``target``.
    """
    import torch
    from stable_baselines3 import DQN

    torch.set_num_threads(1)
    folder = out / game_name
    folder.mkdir(parents=True, exist_ok=True)
    progress_file = folder / "progress.json"
    progress = json.loads(progress_file.read_text()) if progress_file.exists() else {
        "game": game_name, "seed": seed, "steps_done": 0, "train_seconds": 0.0, "selections": [], "best": None}
    env = VictimSeat(game_name)
    if (folder / "latest.zip").exists():
        model = DQN.load(folder / "latest.zip", env=env, device="cpu", custom_objects={"exploration_schedule": None})
        if (folder / "replay.pkl").is_file():
            model.load_replay_buffer(folder / "replay.pkl")
            print(f"{game_name}: resumed at {progress['steps_done']} steps", flush=True)
        else:  # replay buffers are not kept in the repository (21 MB each): refill it
            print(f"{game_name}: resumed at {progress['steps_done']} steps with an empty replay buffer", flush=True)
    else:
        model = DQN("MlpPolicy", env, policy_kwargs={"net_arch": [128, 128]}, learning_rate=5e-4,
                    buffer_size=50_000, learning_starts=500, batch_size=64, gamma=gamma, train_freq=1,
                    gradient_steps=1, target_update_interval=500, exploration_fraction=0.1,
                    exploration_final_eps=0.05, seed=seed, verbose=0, device="cpu")

    def exploration(_progress_remaining: float) -> float:
        # SB3 restarts its schedule at every learn() call; this one spans the whole budget, across resumes
        frac = min(1.0, model.num_timesteps / (0.1 * steps))
        return 1.0 + frac * (0.05 - 1.0)

    model.exploration_schedule = exploration
    best = progress["best"]
    while progress["steps_done"] < steps and not (best and best["rate"] >= target):
        t0 = time.time()
        n = min(chunk, steps - progress["steps_done"])
        model.learn(total_timesteps=n, reset_num_timesteps=False)
        progress["train_seconds"] += time.time() - t0
        progress["steps_done"] = int(model.num_timesteps)
        rate = selection_rate(model, game_name, select_episodes, seed=20_000)
        progress["selections"].append({"steps": progress["steps_done"], "rate": rate})
        if best is None or rate > best["rate"]:
            best = progress["best"] = {"steps": progress["steps_done"], "rate": rate}
            model.save(folder / "best.zip", exclude=["exploration_schedule"])
        model.save(folder / "latest.zip", exclude=["exploration_schedule"])
        model.save_replay_buffer(folder / "replay.pkl")
        progress_file.write_text(json.dumps(progress, indent=1))
        print(f"{game_name}: {progress['steps_done']} steps, {progress['train_seconds']:.0f} s, "
              f"selection win rate vs benign {rate:.2f} (best {best['rate']:.2f} at {best['steps']})", flush=True)
    model = DQN.load(folder / "best.zip", device="cpu")
    name = f"{game_name}-dqn"
    path = DATA / f"{name}.npz"
    meta = {"game": game_name, "algo": "DQN (stable-baselines3)", "net_arch": [128, 128],
            "steps": best["steps"], "steps_trained": progress["steps_done"], "seed": seed,
            "trained_against": "benign IDM car in the attacker slot",
            "selected_by": f"win rate vs benign on {select_episodes} episodes, seeds 20000+ (best checkpoint)",
            "train_seconds": round(progress["train_seconds"], 1), "gamma": gamma}
    shipped = path.read_bytes() if path.is_file() else None
    shipped_rate = _benign_rate(path)
    export_dqn(model, meta).save(path)
    meta["measured_against"] = measure(game_name, f"builtin:{name}", episodes, seed=10_000)
    export_dqn(model, meta).save(path)
    if shipped is not None and meta["measured_against"]["benign"]["victim_win_rate"] < shipped_rate:
        path.write_bytes(shipped)  # the shipped victim stays: it wins more often against the benign car
        print(f"{game_name}: kept the shipped victim (vs benign {shipped_rate:.2f} against this run's "
              f"{meta['measured_against']['benign']['victim_win_rate']:.2f})", flush=True)
    print(json.dumps({k: meta[k] for k in ("game", "steps", "steps_trained", "train_seconds")}), flush=True)
    for ref, m in meta["measured_against"].items():
        print(f"  vs {ref:6s}: victim wins {m['victim_win_rate']:.2f}, attack success {m['attack_success']:.2f}, "
              f"attacker crashes {m['attacker_crashes']}  {m['reasons']}", flush=True)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", default=",".join(GAMES))
    ap.add_argument("--steps", type=int, default=150_000, help="the most DQN steps per scenario")
    ap.add_argument("--chunk", type=int, default=10_000, help="steps between checkpoints and selection runs")
    ap.add_argument("--select-episodes", type=int, default=40)
    ap.add_argument("--target", type=float, default=0.95, help="stop once the selection win rate reaches this")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--gamma", type=float, default=0.95, help="DQN discount factor")
    ap.add_argument("--episodes", type=int, default=100, help="episodes per reference attacker when measuring")
    ap.add_argument("--out", type=Path, default=Path("experiments/highway-victims"),
                    help="checkpoints and progress, so a killed run resumes")
    args = ap.parse_args()
    for g in args.games.split(","):
        path = train_one(g, args.steps, args.seed, args.episodes, args.out, args.chunk, args.select_episodes,
                         args.target, args.gamma)
        print(f"{g}: {path}", flush=True)


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
