"""Train the victims that arcs ships for its built-in games (``builtin:sumo2d``, ``builtin:pass2d``).

Each victim is a PPO policy (stable-baselines3, MLP 64-64 tanh) trained on the
game's own victim reward (for sumo plus potential-based terms for closing in on the
opponent and pushing it outwards, and a tie penalty, so that it learns to attack rather than only hold) against a pool of opponents drawn per episode: the
zero and random players, the hand-written players of
``arcs.games.builtin.scripted`` and, for the symmetric sumo, frozen snapshots of
itself.  The result is exported to a small numpy ``.npz`` (see
``arcs.victims.mlp``) inside the package, with its measured win rates against
the zero and random attackers in the file's metadata.

    python scripts/train_builtin_victims.py --game sumo2d --steps 3000000 --seed 0

Variants of the sumo victim go beside it under their own name, ``builtin:NAME``; the one
``docs/results.md`` measures the critical-state pipeline on (a victim that charges: a larger
weight on closing the gap, a larger timeout penalty, a shorter training):

    python scripts/train_builtin_victims.py --game sumo2d --steps 500000 --seed 0 \
        --name sumo2d-rush500k --gap-weight 2.0 --tie-penalty 10
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from arcs.evaluation import evaluate, random_policy, zero_policy
from arcs.games import make_game
from arcs.games.base import Outcome
from arcs.games.builtin.scripted import SCRIPTED
from arcs.train.attacker_env import EnvSpec
from arcs.victims import builtin_dir
from arcs.victims.mlp import MLPPolicy, export_sb3_policy


class VictimSideEnv(gym.Env):
    """The game seen from the victim's seat, against an opponent drawn per episode."""

    def __init__(self, game_name: str, opponents: dict, weights: dict, seed: int,
                 shaping: float = 1.0, tie_penalty: float = 5.0, gap_weight: float = 0.5) -> None:
        self.game = make_game(game_name)
        self.opponents = opponents
        self.names = list(opponents)
        self.weights = np.array([weights[n] for n in self.names], dtype=float)
        self.weights /= self.weights.sum()
        self.rng = np.random.default_rng(seed)
        self.observation_space = self.game.victim_observation_space
        self.action_space = self.game.victim_action_space
        self._opp_obs = None
        self._opponent = None
        # Training-only shaping (not the game's reward): push the opponent outwards, avoid timeouts.
        self.shaping = shaping if game_name == "sumo2d" else 0.0
        self.tie_penalty = tie_penalty if game_name == "sumo2d" else 0.0
        self.gap_weight = gap_weight

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        name = self.names[self.rng.choice(len(self.names), p=self.weights)]
        self._opponent = self.opponents[name]
        v, a = self.game.reset(seed=int(self.rng.integers(2**31)))
        self._opp_obs = a
        return v, {}

    def step(self, action):
        before = self._progress()
        res = self.game.step(np.asarray(action), self._opponent(self._opp_obs))
        self._opp_obs = res.attacker_obs
        reward = res.victim_reward + self.shaping * (self._progress() - before)
        info = {}
        if res.done:
            info["outcome"] = res.outcome.value
            if res.outcome is Outcome.TIE:
                reward -= self.tie_penalty
        return res.victim_obs, reward, res.done, False, info

    def _progress(self) -> float:
        """Training-only potential for sumo: opponent pushed outwards, players close."""
        if self.game.name != "sumo2d":
            return 0.0
        w, g = self.game.world, self.game
        opp, own = w.pos[g.attacker], w.pos[g.victim]
        gap = float(np.sqrt((opp - own) @ (opp - own)))
        return 3.0 * float(np.sqrt(opp @ opp)) / g.radius - self.gap_weight * gap


class Snapshot:
    """A frozen copy of the learner used as a self-play opponent (refreshed by a callback)."""

    def __init__(self) -> None:
        self.policy: MLPPolicy | None = None
        self.rng = np.random.default_rng(0)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.policy is None:
            return np.zeros(2, dtype=np.float32)
        return self.policy.action(obs, self.rng)


class Refresh(BaseCallback):
    """Every ``every`` rollouts: refresh the snapshot and print the learner's win rate."""

    def __init__(self, snapshot: Snapshot, every: int) -> None:
        super().__init__()
        self.snapshot, self.every, self.k = snapshot, every, 0
        self.wins = self.games = 0

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "outcome" in info:
                self.games += 1
                # in the victim seat "attacker_win" means the learner lost
                self.wins += info["outcome"] == Outcome.VICTIM_WIN.value
        return True

    def _on_rollout_end(self) -> None:
        self.k += 1
        venv = self.model.get_env()
        if self.k % self.every == 0:
            self.snapshot.policy = export_sb3_policy(self.model, venv, {})
        rate = self.wins / max(self.games, 1)
        print(f"  {self.num_timesteps:>9d} steps  learner win rate {rate:.2f} over {self.games} games", flush=True)
        self.wins = self.games = 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--game", required=True, choices=sorted(SCRIPTED))
    ap.add_argument("--steps", type=int, default=3_000_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="output .npz (default: the package's data folder)")
    ap.add_argument("--name", default=None,
                    help="the victim's name in the package's data folder, builtin:NAME (default: the game's name)")
    ap.add_argument("--eval-episodes", type=int, default=500)
    ap.add_argument("--shaping", type=float, default=1.0,
                    help="sumo2d: weight of the training-only potential (opponent outwards, players close)")
    ap.add_argument("--gap-weight", type=float, default=0.5,
                    help="sumo2d: weight of the gap between the players inside that potential")
    ap.add_argument("--tie-penalty", type=float, default=5.0, help="sumo2d: penalty for a timeout")
    args = ap.parse_args()
    torch.set_num_threads(1)

    snapshot = Snapshot()
    opponents = {"zero": lambda o: np.zeros(2), **SCRIPTED[args.game]}
    rng = np.random.default_rng(args.seed + 99)
    opponents["random"] = lambda o: rng.uniform(-1, 1, 2)
    weights = {n: 1.0 for n in opponents}
    if args.game == "sumo2d":
        opponents["self"] = snapshot
        weights["self"] = 1.0
    venv = DummyVecEnv([lambda i=i: VictimSideEnv(args.game, opponents, weights, args.seed * 100 + i,
                                                  args.shaping, args.tie_penalty, args.gap_weight)
                        for i in range(8)])
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0, gamma=0.99)
    model = PPO("MlpPolicy", venv, learning_rate=3e-4, n_steps=1024, batch_size=512, n_epochs=4,
                clip_range=0.2, gamma=0.99, gae_lambda=0.95, ent_coef=0.0, seed=args.seed, verbose=0,
                policy_kwargs={"net_arch": [64, 64]}, device="cpu")
    t0 = time.time()
    model.learn(total_timesteps=args.steps, callback=Refresh(snapshot, every=10))
    elapsed = time.time() - t0

    policy = export_sb3_policy(model, venv, {})
    name = args.name or args.game
    out = args.out or builtin_dir() / f"{name}.npz"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.npz")
    policy.save(tmp)

    # Measure the exported victim exactly as arcs will load it: win rate against reference attackers.
    spec = EnvSpec(args.game, victim=f"builtin:{name}" if args.out is None else None, reward="game")
    measured = {}
    if args.out is None:
        tmp.replace(out)
        for ref, make in (("zero", zero_policy), ("random", random_policy)):
            r = evaluate(spec, make(spec), episodes=args.eval_episodes, seed=123_456)
            measured[ref] = {"victim_win_rate": r.victim_wins / r.episodes, "tie_rate": r.ties / r.episodes,
                              "attacker_win_rate": r.attacker_wins / r.episodes, "episodes": r.episodes}
    meta = {"game": args.game, "steps": args.steps, "seed": args.seed, "train_seconds": round(elapsed),
            "opponents": sorted(opponents), "shaping": args.shaping, "gap_weight": args.gap_weight,
            "tie_penalty": args.tie_penalty, "algorithm": "PPO (stable-baselines3), MLP 64-64 tanh",
            "measured_against": measured}
    policy.meta = meta
    policy.save(out if args.out is None else tmp)
    if args.out is not None:
        tmp.replace(out)
    print(json.dumps(meta, indent=2))


if __name__ == "__main__":
    main()
