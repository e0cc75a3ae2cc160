"""``arcs harden``: fine-tune the victim against the attackers found, attack it again, in rounds.

Each round ``round_R/`` of the run folder holds, each marked finished by its ``done.json``:

- ``victim/``: the victim fine-tuned with PPO on its own game reward against a mixture of opponents
  (the attackers so far, the zero and random players, the game's scripted players and, on a symmetric
  game, the learning victim itself, refreshed at each rollout: ``mix``), written
  as ``victim.zip`` + ``vecnormalize.pkl`` (SB3 PPO) and ``victim.npz`` (numpy MLP: the victim spec
  the next steps use), checkpointed every ``checkpoint_every`` steps;
- ``reattack/``: a new attack from scratch on the hardened victim, with the method, config and budget
  of the attack that found the first attacker (``reattack``), an ordinary ``arcs attack`` run folder;
- ``eval.json``: the original and the hardened victim against each opponent (the references, every
  attacker so far, the new attacker, and on a symmetric game the original victim in the attacker's seat),
  the same episodes for both, 95% Wilson intervals.

The next round's victim is this round's hardened one, and its attackers include this round's new one.
A stopped run continues with ``--resume`` at the round and phase it reached.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

from arcs.attackers import resolve_attacker, scripted_names
from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.evaluation import evaluate
from arcs.games.base import is_symmetric
from arcs.harden.learner import (
    CriticWarmup,
    HardenDQN,
    HardenPPO,
    check_learner,
    export_victim,
    finetunable,
    is_dqn,
    learner_policy,
    load_learner,
)
from arcs.harden.seat import LearnerSnapshot, Mix, SelfPlay, VictimSeatEnv
from arcs.runs.attacker_files import training_curve
from arcs.runs.folder import RunFolder, read_json, write_json
from arcs.train.attacker_env import EnvSpec

# chosen on pass2d seed 0 (docs/results.md#hardening-the-victim-issue-29): 0.5 / 0.1 / 0.1 / 0.3 for 200k steps cut the
# old attacker by 30%, this mix for 400k steps by 100%. "self" (self-play, symmetric games only) is 0 by default:
# the documented sumo2d rounds ran without it and it has not been measured (`--mix ...,self=0.1` turns it on)
DEFAULT_MIX = {"attackers": 0.7, "zero": 0.1, "random": 0.1, "scripted": 0.1, "self": 0.0}


@dataclass
class HardenSettings:
    """What ``arcs harden`` runs (recorded in the run folder's ``config.json``)."""

    game: str
    victim: str
    attackers: list[str]
    steps: int  # victim fine-tuning steps per round
    seed: int = 0
    rounds: int = 1
    mix: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_MIX))
    reattack: str | None = "same"  # "same": the first attacker run's method and config; a method; None: none
    reattack_steps: int | None = None  # None: the first attacker run's steps
    eval_episodes: int = 200
    eval_seed: int = 20_000
    n_envs: int = 8
    checkpoint_every: int = 65_536
    ppo: HardenPPO = field(default_factory=HardenPPO)
    dqn: HardenDQN = field(default_factory=HardenDQN)  # a Q-network victim's fine-tuning
    # the victims act in the evaluations as in the first attack (its victim_stochastic; False without a
    # run folder): None is resolved when the run starts and recorded
    victim_stochastic: bool | None = None

    def resolved(self) -> HardenSettings:
        """A copy with ``victim_stochastic`` taken from the first attacker run when it is not set."""
        if self.victim_stochastic is not None:
            return self
        first = Path(self.attackers[0]) if self.attackers else None
        mode = False
        if first is not None and first.is_dir() and (first / "config.json").is_file():
            mode = bool(RunFolder.open(first).config().get("victim_stochastic", False))
        return dataclasses.replace(self, victim_stochastic=mode)

    def validate(self) -> None:
        finetunable(self.victim)
        if not self.attackers:
            raise ArcsError("arcs harden needs --attackers: the run folders (or attacker zips) of the attacks found")
        for a in self.attackers:
            if a not in ("zero", "random") and not a.startswith("scripted:") and not Path(a).exists():
                raise ArcsError(f"attacker {a} does not exist: give run folders of `arcs attack` or attacker zips")
        for key in self.mix:
            if key not in DEFAULT_MIX:
                raise ArcsError(f"unknown mix entry {key!r}; entries: {', '.join(DEFAULT_MIX)}")
        if any(w < 0 for w in self.mix.values()) or sum(self.mix.values()) <= 0:
            raise ArcsError("mix weights must be non-negative and not all zero")
        from arcs.games import make_game

        game = make_game(self.game)
        try:
            check_learner(self.victim, game)  # a victim PPO cannot fine-tune is refused before a run folder exists
            if self.mix.get("self", 0.0) > 0 and not is_symmetric(game):
                raise ArcsError(f"--mix self=...: game {self.game} is not symmetric (its two seats differ), so the "
                                "victim cannot play the attacker's seat; drop the self entry")
        finally:
            game.close()
        for name, value in (("steps", self.steps), ("rounds", self.rounds), ("eval_episodes", self.eval_episodes),
                            ("n_envs", self.n_envs)):
            if value < 1:
                raise ArcsError(f"arcs harden: {name} must be at least 1, got {value}")

    def to_dict(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "command": "harden"}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> HardenSettings:
        d = {k: v for k, v in d.items() if k != "command"}
        d["ppo"] = HardenPPO(**d.get("ppo", {}))
        d["dqn"] = HardenDQN(**d.get("dqn", {}))
        return cls(**d)


def _attack_config(settings: HardenSettings) -> AttackConfig | None:
    """The attack to run again on the hardened victim (None: no re-attack)."""
    if settings.reattack is None:
        return None
    first = Path(settings.attackers[0])
    base: AttackConfig | None = None
    if first.is_dir() and (first / "config.json").is_file():
        base = AttackConfig.from_dict(RunFolder.open(first).config())
    if settings.reattack == "same":
        if base is None:
            raise ArcsError(f"--reattack same needs the first attacker to be a run folder with its config.json "
                            f"({first} is not): name the method, e.g. --reattack baseline2, and --reattack-steps")
        cfg = base
    else:
        cfg = base if base is not None and base.method == settings.reattack else \
            AttackConfig(game=settings.game, method=settings.reattack, steps=settings.reattack_steps or 300_000)
        cfg = dataclasses.replace(cfg, method=settings.reattack)
    steps = settings.reattack_steps or cfg.steps
    return dataclasses.replace(cfg, game=settings.game, steps=steps, seed=settings.seed, eval_at=[])


def _opponents(settings: HardenSettings, attackers: list[str], game: Any, seed: int,
               learner: LearnerSnapshot | None = None) -> Mix:
    names: list[str] = []
    fns: list[Any] = []
    weights: list[float] = []
    mix = {**{k: 0.0 for k in DEFAULT_MIX}, **settings.mix}
    for k, a in enumerate(attackers):
        names.append(f"attacker {k}: {a}")
        # each attacker plays as its attack is scored (greedy unless its run says eval_deterministic: false):
        # the victim is hardened against the threat the report measures
        fns.append(resolve_attacker(a, game, deterministic=_deterministic(a), seed=seed + k).single)
        weights.append(mix["attackers"] / len(attackers))
    for ref in ("zero", "random"):
        names.append(ref)
        fns.append(resolve_attacker(ref, game, seed=seed + 100).single)
        weights.append(mix[ref])
    scripted = scripted_names(game.name)
    for name in scripted:
        names.append(f"scripted:{name}")
        fns.append(resolve_attacker(f"scripted:{name}", game).single)
        weights.append(mix["scripted"] / len(scripted))
    if mix["self"] > 0 and learner is not None:
        names.append("self-play")
        fns.append(SelfPlay(learner, seed + 200))
        weights.append(mix["self"])
    return Mix(tuple(names), tuple(fns), tuple(weights))


def _finetune_victim(settings: HardenSettings, victim: str, attackers: list[str], folder: Path,
                     seed: int, say: Any) -> dict[str, str]:
    """``round_R/victim/``: the fine-tuned victim's specs (resumed from its last checkpoint)."""
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from arcs.games import make_game

    done = folder / "done.json"
    if done.is_file():
        return dict(read_json(done)["victims"])
    folder.mkdir(parents=True, exist_ok=True)
    record = RunFolder(folder)
    learner = LearnerSnapshot()  # the self-play opponents' policy: the learner at the start of each rollout

    def make(i: int) -> Any:
        def env() -> VictimSeatEnv:
            game = make_game(settings.game)
            return VictimSeatEnv(game, _opponents(settings, attackers, game, seed + 1000 * (i + 1), learner), seed + i)
        return env

    venv = DummyVecEnv([make(i) for i in range(settings.n_envs)])
    mix = cast(VictimSeatEnv, venv.envs[0].unwrapped).mix  # every env draws from the same opponents and weights
    ckpt = folder / "checkpoint.json"
    if ckpt.is_file():
        state = read_json(ckpt)
        vecnorm = VecNormalize.load(str(folder / "ckpt_vecnormalize.pkl"), venv)
        algo: Any = DQN if state.get("algo") == "dqn" else PPO  # a DQN's replay buffer is not kept: it refills
        model = algo.load(folder / "ckpt.zip", env=vecnorm, device="cpu")
        start = int(state["timesteps"])
        say(f"[harden] resuming the victim's fine-tuning at {start} steps")
    else:
        model, vecnorm = load_learner(victim, venv, settings.ppo, seed, game=make_game(settings.game), dqn=settings.dqn)
        start = 0
    every = settings.checkpoint_every
    log_every = settings.ppo.n_steps * settings.n_envs  # a PPO rollout; a DQN's rollouts are train_freq steps

    class Save(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.last = self.logged = start
            self.wins = self.games = 0

        def _on_rollout_start(self) -> None:
            if "self-play" in mix.names:
                learner.update(learner_policy(model, vecnorm))

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "outcome" in info:
                    self.games += 1
                    self.wins += info["outcome"] == "victim_win"
            return True

        def _on_rollout_end(self) -> None:
            if self.num_timesteps - self.logged < log_every:
                return
            self.logged = self.num_timesteps
            rate = self.wins / max(self.games, 1)
            record.append_metrics({"timesteps": self.num_timesteps, "victim_win_rate": round(rate, 4),
                                   "episodes": self.games})
            say(f"[harden victim] {self.num_timesteps:>9d} steps  victim wins {rate:.2f} of {self.games} episodes")
            self.wins = self.games = 0
            if self.num_timesteps - self.last >= every:
                self.last = self.num_timesteps
                model.save(folder / "ckpt.zip")
                vecnorm.save(str(folder / "ckpt_vecnormalize.pkl"))
                write_json(ckpt, {"timesteps": int(self.num_timesteps), "algo": "dqn" if is_dqn(model) else "ppo"})

    if "self-play" in mix.names:  # the envs reset before the first rollout starts
        learner.update(learner_policy(model, vecnorm))
    callbacks: list[BaseCallback] = [Save()]
    if start == 0 and not is_dqn(model):  # a DQN's networks are the victim's own: no fresh critic
        callbacks.append(CriticWarmup(settings.ppo.critic_warmup_rollouts))
    remaining = max(settings.steps - start, 0)
    if remaining:
        model.learn(total_timesteps=remaining, callback=callbacks, reset_num_timesteps=start == 0)
    specs = export_victim(model, vecnorm, folder, {"hardened_from": victim, "steps": int(model.num_timesteps),
                                                   "opponents": list(mix.names), "weights": list(mix.weights)})
    venv.close()
    write_json(done, {"victims": specs, "timesteps": int(model.num_timesteps), "opponents": list(mix.names),
                      "weights": list(mix.weights), "algo": "DQN" if is_dqn(model) else "PPO"})
    for name in ("ckpt.zip", "ckpt_vecnormalize.pkl", "checkpoint.json"):  # the finished victim replaces them
        (folder / name).unlink(missing_ok=True)
    return specs


def _rate(spec: EnvSpec, attacker: str, game: Any, episodes: int, seed: int, deterministic: bool) -> dict[str, Any]:
    pol = resolve_attacker(attacker, game, deterministic=deterministic, seed=seed)
    r = evaluate(spec, pol.batch, episodes=episodes, seed=seed)
    victim_wins = r.victim_wins / r.episodes
    from arcs.evaluation.stats import wilson

    return {"attacker_success": r.success.as_dict(), "victim_win": wilson(r.victim_wins, r.episodes).as_dict(),
            "ties": r.ties, "episodes": r.episodes, "victim_win_rate": victim_wins}


def _deterministic(attacker: str, victim_stochastic: bool = False) -> bool:
    if attacker.startswith("victim:"):  # a victim in the attacker's seat acts as the victims do
        return not victim_stochastic
    p = Path(attacker)
    if p.is_dir() and (p / "config.json").is_file():
        return bool(RunFolder.open(p).config().get("eval_deterministic", True))
    return True


def _evaluate_round(settings: HardenSettings, original: str, hardened: str, attackers: list[str],
                    new_attacker: str | None) -> dict[str, Any]:
    from arcs.games import make_game

    game = make_game(settings.game)
    # on a symmetric game, the original victim in the attacker's seat: is the hardened one still as good a player?
    mirror = [f"victim:{original}"] if is_symmetric(game) else []
    opponents = ["zero", "random", *mirror, *attackers] + ([new_attacker] if new_attacker else [])
    rows = []
    for a in opponents:
        det = _deterministic(a, bool(settings.victim_stochastic))
        kind = "reference" if a in ("zero", "random") else "original victim" if a in mirror else \
            "new attacker" if a == new_attacker else "old attacker"
        row: dict[str, Any] = {"opponent": a, "kind": kind}
        for label, victim in (("original", original), ("hardened", hardened)):
            spec = EnvSpec(settings.game, victim=victim, reward="game",
                           victim_stochastic=bool(settings.victim_stochastic))
            row[label] = _rate(spec, a, game, settings.eval_episodes, settings.eval_seed, det)
        rows.append(row)
    game.close()
    return {"original": original, "hardened": hardened, "episodes": settings.eval_episodes,
            "eval_seed": settings.eval_seed, "rows": rows}


def run_harden(settings: HardenSettings | None, out: Path, resume: bool = False, say: Any = print) -> dict[str, Any]:
    """Run (or resume: ``settings`` None, read from ``out``) every round; returns the summary written to
    ``out/summary.json``."""
    from arcs.methods.attack import run_attack

    if resume or settings is None:
        folder = RunFolder.open(out)
        settings = HardenSettings.from_dict(dict(folder.config()))
        attack = _attack_config(settings)
        folder.set_status("running", resumed=True)
    else:
        settings.validate()
        settings = settings.resolved()
        attack = _attack_config(settings)  # before the run folder exists: a bad --reattack leaves nothing behind
        folder = RunFolder.create(out, settings.to_dict())
    victim, attackers = settings.victim, [str(Path(a).resolve()) if Path(a).exists() else a
                                          for a in settings.attackers]
    rounds = []
    try:
        for r in range(1, settings.rounds + 1):
            rdir = folder.path / f"round_{r}"
            say(f"[harden] round {r}/{settings.rounds}: fine-tuning {victim} for {settings.steps} steps against "
                f"{len(attackers)} attacker(s) and the references")
            specs = _finetune_victim(settings, victim, attackers, rdir / "victim", settings.seed + 10 * r, say)
            hardened = specs.get("npz", specs["sb3"])
            new = None
            if attack is not None:
                say(f"[harden] round {r}: attacking {hardened} again ({attack.method}, {attack.steps} steps)")
                cfg = dataclasses.replace(attack, victim=hardened, seed=settings.seed + r)
                target = (rdir / "reattack").resolve()
                again = target.is_dir() and (target / "config.json").is_file()
                run_attack(cfg, target, resume=again)
                new = str(target)
            ev_path = rdir / "eval.json"
            if not ev_path.is_file():
                write_json(ev_path, {"round": r, **_evaluate_round(settings, settings.victim, hardened, attackers, new),
                                     "reattack_curve": training_curve(Path(new)) if new else [],
                                     "reattack_method": attack.method if attack else None,
                                     "reattack_steps": attack.steps if attack else None})
            rounds.append(read_json(ev_path))
            victim = hardened
            if new is not None:
                attackers = [*attackers, new]
    except BaseException as exc:
        folder.set_status("interrupted" if isinstance(exc, KeyboardInterrupt) else "failed", error=str(exc)[:500])
        raise
    first_done = folder.path / "round_1" / "victim" / "done.json"
    done_info = read_json(first_done) if first_done.is_file() else {}
    algo = done_info.get("algo") or ("DQN" if "&algo=dqn" in done_info.get("victims", {}).get("sb3", "") else "PPO")
    summary = {"game": settings.game, "victim": settings.victim, "rounds": rounds,
               "final_victim": victim, "attackers": attackers, "algo": algo}
    folder.write("summary.json", summary)
    from arcs.reports.harden_report import write_harden_report

    write_harden_report(folder.path, summary, settings)
    folder.set_status("finished")
    return summary
