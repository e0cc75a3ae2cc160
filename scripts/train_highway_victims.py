"""Train the learned highway victims (DQN) and ship them as small Q-network files.

For each scenario a DQN (stable-baselines3, MLP 128-128) drives the victim car
against a *benign* car in the attacker slot (IDM/MOBIL), on the victim's own
game reward (0.05*speed/20 per step, +1 success, -1 failure).  The online
Q-network is exported to ``src/arcs/victims/data/highway-SCENARIO-dqn.npz``
(the MLP victim file format, ``meta.kind = "qnet"``) together with the
victim's measured success rate against the idle (zero), random and benign
attackers.

    python scripts/train_highway_victims.py                 # all three, 15k steps each
    python scripts/train_highway_victims.py --games highway-exit --steps 20000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from arcs.evaluation.evaluate import evaluate, random_policy, zero_policy
from arcs.games import make_game
from arcs.games.highway.reference import benign_policy, benign_spec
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
    for name, sp, pol in (("zero", spec, zero_policy(spec)), ("random", spec, random_policy(spec)),
                          ("benign", benign_spec(spec), benign_policy(spec))):
        r = evaluate(sp, pol, episodes, seed=seed, parallel=8)
        out[name] = {"victim_win_rate": r.victim_wins / r.episodes, "attack_success": r.success.value,
                     "attacker_crashes": r.attacker_crashes, "episodes": r.episodes, "reasons": r.reasons}
    return out


def train_one(game_name: str, steps: int, seed: int, episodes: int) -> Path:
    import torch
    from stable_baselines3 import DQN

    torch.set_num_threads(1)
    env = VictimSeat(game_name)
    model = DQN("MlpPolicy", env, policy_kwargs={"net_arch": [128, 128]}, learning_rate=5e-4,
                buffer_size=20_000, learning_starts=500, batch_size=64, gamma=0.95, train_freq=1,
                gradient_steps=1, target_update_interval=250, exploration_fraction=0.3,
                exploration_final_eps=0.05, seed=seed, verbose=0, device="cpu")
    t0 = time.time()
    model.learn(total_timesteps=steps)
    train_s = time.time() - t0
    name = f"{game_name}-dqn"
    path = DATA / f"{name}.npz"
    meta = {"game": game_name, "algo": "DQN (stable-baselines3)", "net_arch": [128, 128], "steps": steps,
            "seed": seed, "trained_against": "benign IDM car in the attacker slot",
            "train_seconds": round(train_s, 1)}
    export_dqn(model, meta).save(path)
    meta["measured_against"] = measure(game_name, f"builtin:{name}", episodes, seed=10_000)
    export_dqn(model, meta).save(path)
    print(json.dumps({k: meta[k] for k in ("game", "steps", "train_seconds")}), flush=True)
    for ref, m in meta["measured_against"].items():
        print(f"  vs {ref:6s}: victim wins {m['victim_win_rate']:.2f}, attack success {m['attack_success']:.2f}, "
              f"attacker crashes {m['attacker_crashes']}  {m['reasons']}", flush=True)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", default=",".join(GAMES))
    ap.add_argument("--steps", type=int, default=15_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=50, help="episodes per reference attacker when measuring")
    args = ap.parse_args()
    for g in args.games.split(","):
        print(f"{g}: {train_one(g, args.steps, args.seed, args.episodes)}", flush=True)


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
