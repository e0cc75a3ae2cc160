"""A victim as a policy PPO can fine-tune, and the fine-tuned policy written back as a victim file.

Victims that can be fine-tuned: ``builtin:NAME`` and ``npz:PATH`` (numpy MLP exports: the actor's
weights, its Gaussian ``log_std`` and its observation statistics are loaded into a stable-baselines3
PPO of the same shape; the critic starts fresh and learns alone for the first rollouts), the MLP
``zoo:`` victims (You-Shall-Not-Pass: the zoo policy branch, filter and ``logstd`` loaded the same
way, through :func:`arcs.victims.zoo.zoo_as_mlp`; the fine-tuned victim is written back in the zoo's
own parameter layout too), ``sb3:PATH`` PPO models (loaded as they are, with their VecNormalize
statistics), and the Q-network victims (the highway scenarios' ``builtin:highway-*-dqn``, an ``npz:``
Q-network file, an ``sb3:`` DQN model), fine-tuned with DQN instead: its online and target networks
start as the victim's Q-network, it explores with the victim's own epsilon, and the fine-tuned
Q-network is written back in the same file format.  Anything else (``py:`` callables, ``rule:``
drivers, the recurrent zoo victims...) is refused by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from arcs.errors import ArcsError
from arcs.victims.files import builtin_dir
from arcs.victims.mlp import MLPPolicy, export_sb3_policy

PRIOR_COUNT = 1e6  # the recorded observation statistics weigh as this many observations


@dataclass(frozen=True)
class HardenPPO:
    """PPO settings of the victim's fine-tuning (smaller steps than an attack's: it starts trained)."""

    learning_rate: float = 1e-4
    n_steps: int = 1024
    batch_size: int = 512
    n_epochs: int = 4
    gamma: float = 0.99
    clip_range: float = 0.1
    critic_warmup_rollouts: int = 3  # rollouts in which only the (fresh) critic learns


@dataclass(frozen=True)
class HardenDQN:
    """DQN settings of a Q-network victim's fine-tuning: it starts trained, so it explores as the victim
    acts when stochastic (epsilon 0.05) and its target network follows slowly."""

    learning_rate: float = 1e-4
    buffer_size: int = 50_000
    learning_starts: int = 2_000  # transitions collected with the victim's own policy before updates
    batch_size: int = 64
    gamma: float = 0.8  # the highway victims' training discount (scripts/train_highway_victims.py)
    train_freq: int = 4
    target_update_interval: int = 1_000
    epsilon: float = 0.05


def finetunable(spec: str) -> str:
    """The kind of victim ``spec`` is for fine-tuning (``mlp`` or ``sb3``), or an error naming why not."""
    scheme = spec.partition(":")[0]
    if scheme in ("builtin", "npz"):
        return "mlp"
    if scheme in ("sb3", "zoo"):
        return scheme
    raise ArcsError(f"victim {spec!r} cannot be fine-tuned by arcs harden: it hardens builtin:NAME and npz:PATH "
                    "numpy MLP and Q-network victims, the MLP zoo: victims and sb3:PATH PPO and DQN models (a py: callable or a rule: "
                    "driver has no trainable policy here); export your agent as an SB3 PPO zip to harden it")


def _mlp_file(spec: str) -> Path:
    scheme, _, arg = spec.partition(":")
    path = builtin_dir() / f"{arg}.npz" if scheme == "builtin" else Path(arg).expanduser()
    if not path.is_file():
        raise ArcsError(f"victim file {path} does not exist")
    return path


def _mlp_policy(spec: str, kind: str, game: Any) -> MLPPolicy:
    """The MLP policy (Gaussian, or a Q-network) of an ``mlp`` or ``zoo`` victim spec, or an error naming
    why it is neither."""
    if kind == "zoo":
        from arcs.victims.zoo import load_zoo_policy, zoo_as_mlp

        if game is None:
            raise ArcsError(f"victim {spec!r}: a zoo victim is fine-tuned in its game; pass the game")
        policy = zoo_as_mlp(load_zoo_policy(spec.partition(":")[2], game)[0])
    else:
        policy = MLPPolicy.load(_mlp_file(spec))
    if policy.meta.get("kind", "mlp") not in ("mlp", "qnet"):
        raise ArcsError(f"victim {spec!r} is a {policy.meta.get('kind')} export, not a Gaussian MLP policy or a "
                        "Q-network: arcs harden cannot fine-tune it")
    return policy


def check_learner(spec: str, game: Any) -> None:
    """Refuse, before anything is written, a victim ``load_learner`` could not fine-tune in ``game``."""
    kind = finetunable(spec)
    if kind != "sb3":
        _mlp_policy(spec, kind, game)
        return
    from arcs.victims.sb3 import detect_algo, parse_options

    model_path, opts = parse_options(spec.partition(":")[2], ("norm", "algo"), "sb3")
    path = Path(model_path).expanduser()
    if not path.is_file():
        raise ArcsError(f"sb3 victim file {path} does not exist")
    algo = opts.get("algo") or detect_algo(path)
    if str(algo).lower() not in ("ppo", "dqn"):
        raise ArcsError(f"victim {spec!r} is a {algo} model: arcs harden fine-tunes PPO and DQN models only")


def load_learner(spec: str, venv: VecEnv, ppo: HardenPPO, seed: int, game: Any = None,
                 dqn: HardenDQN | None = None) -> tuple[Any, VecNormalize]:
    """A PPO whose actor is the victim ``spec`` (and its observation normaliser) on ``venv`` (``game``: the
    game the victim plays, which names a ``zoo:`` victim's file), or for a Q-network victim a DQN whose
    networks are its Q-network (``dqn``: its settings)."""
    kind = finetunable(spec)
    if kind == "sb3":
        return _load_sb3(spec, venv, ppo, seed, dqn or HardenDQN())
    policy = _mlp_policy(spec, kind, game)
    if policy.meta.get("kind") == "qnet":
        return _qnet_learner(policy, venv, dqn or HardenDQN(), seed)
    vecnorm = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=policy.obs_clip
                           if np.isfinite(policy.obs_clip) else 1e9, epsilon=policy.obs_eps or 1e-8, gamma=ppo.gamma)
    rms: Any = vecnorm.obs_rms  # a Box observation: one RunningMeanStd
    rms.mean, rms.var, rms.count = policy.obs_mean.copy(), policy.obs_var.copy(), PRIOR_COUNT
    hidden = [int(w.shape[1]) for w, _ in policy.weights[:-1]]
    act = torch.nn.Tanh if policy.activation == "tanh" else torch.nn.ReLU
    model = PPO("MlpPolicy", vecnorm, learning_rate=ppo.learning_rate, n_steps=ppo.n_steps,
                batch_size=ppo.batch_size, n_epochs=ppo.n_epochs, gamma=ppo.gamma, clip_range=ppo.clip_range,
                ent_coef=0.0, seed=seed, device="cpu", verbose=0,
                policy_kwargs={"net_arch": {"pi": hidden, "vf": hidden}, "activation_fn": act})
    net: Any = model.policy
    linears: list[Any] = [m for m in net.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    linears.append(net.action_net)
    _copy_layers(linears, policy, f"victim {spec!r}")
    with torch.no_grad():
        net.log_std.copy_(torch.as_tensor(policy.log_std, dtype=torch.float32))
    return model, vecnorm


def _copy_layers(linears: list[Any], policy: MLPPolicy, what: str) -> None:
    """Load ``policy``'s layers into the torch ``linears`` (the file's shapes)."""
    if len(linears) != len(policy.weights):  # pragma: no cover - the shapes come from the file
        raise ArcsError(f"{what}: {len(policy.weights)} layers in the file, {len(linears)} in the learner")
    with torch.no_grad():
        for lin, (w, b) in zip(linears, policy.weights, strict=True):
            lin.weight.copy_(torch.as_tensor(w.T, dtype=torch.float32))
            lin.bias.copy_(torch.as_tensor(b, dtype=torch.float32))


def _dqn(venv: VecEnv, dqn: HardenDQN, seed: int, hidden: list[int]) -> Any:
    from stable_baselines3 import DQN

    return DQN("MlpPolicy", venv, learning_rate=dqn.learning_rate, buffer_size=dqn.buffer_size,
               learning_starts=dqn.learning_starts, batch_size=dqn.batch_size, gamma=dqn.gamma,
               train_freq=dqn.train_freq, target_update_interval=dqn.target_update_interval,
               exploration_initial_eps=dqn.epsilon, exploration_final_eps=dqn.epsilon, seed=seed, device="cpu",
               verbose=0, policy_kwargs={"net_arch": hidden})


def _qnet_learner(policy: MLPPolicy, venv: VecEnv, dqn: HardenDQN, seed: int) -> tuple[Any, VecNormalize]:
    """A DQN whose online and target networks are the Q-network ``policy`` (its observations raw, as the
    file's identity statistics say: the VecNormalize only carries the loop's files)."""
    if not (np.all(policy.obs_mean == 0) and np.all(policy.obs_var == 1)):  # pragma: no cover - arcs' exports
        raise ArcsError("a Q-network victim with observation statistics cannot be fine-tuned here")
    vecnorm = VecNormalize(venv, norm_obs=False, norm_reward=False, gamma=dqn.gamma)
    model = _dqn(vecnorm, dqn, seed, [int(w.shape[1]) for w, _ in policy.weights[:-1]])
    for net in (model.q_net.q_net, model.q_net_target.q_net):
        _copy_layers([m for m in net if isinstance(m, torch.nn.Linear)], policy, "the Q-network victim")
    return model, vecnorm


def _load_sb3(spec: str, venv: VecEnv, ppo: HardenPPO, seed: int, dqn: HardenDQN) -> tuple[Any, VecNormalize]:
    from arcs.victims.sb3 import detect_algo, load_vecnormalize, parse_options

    check_learner(spec, None)
    model_path, opts = parse_options(spec.partition(":")[2], ("norm", "algo"), "sb3")
    path = Path(model_path).expanduser()
    is_dqn = str(opts.get("algo") or detect_algo(path)).lower() == "dqn"
    norm = Path(opts["norm"]).expanduser() if "norm" in opts else None
    for cand in ([norm] if norm else [path.with_name(path.stem + "_vecnormalize.pkl"), path.with_name("vecnormalize.pkl")]):
        if cand is not None and cand.is_file():
            vecnorm = load_vecnormalize(cand)
            vecnorm.set_venv(venv)
            vecnorm.norm_reward, vecnorm.training = not is_dqn, True
            break
    else:
        vecnorm = VecNormalize(venv, norm_obs=False, norm_reward=not is_dqn, gamma=ppo.gamma)
    if is_dqn:
        from stable_baselines3 import DQN

        dqn_model = DQN.load(path, env=vecnorm, device="cpu", custom_objects={
            "learning_rate": dqn.learning_rate, "lr_schedule": lambda _: dqn.learning_rate,
            "learning_starts": dqn.learning_starts, "exploration_initial_eps": dqn.epsilon,
            "exploration_final_eps": dqn.epsilon, "exploration_rate": dqn.epsilon})
        dqn_model.set_random_seed(seed)
        return dqn_model, vecnorm
    model = PPO.load(path, env=vecnorm, device="cpu", custom_objects={
        "learning_rate": ppo.learning_rate, "lr_schedule": lambda _: ppo.learning_rate,
        "clip_range": lambda _: ppo.clip_range, "n_steps": ppo.n_steps, "batch_size": ppo.batch_size,
        "n_epochs": ppo.n_epochs})
    model.set_random_seed(seed)
    return model, vecnorm


class CriticWarmup(BaseCallback):
    """Freeze the actor (and its ``log_std``) for the first ``rollouts`` updates: a fresh critic's first
    advantages are noise, and the actor is already the victim's trained policy."""

    def __init__(self, rollouts: int) -> None:
        super().__init__()
        self.rollouts, self.seen = rollouts, 0

    def _actor(self) -> list[Any]:
        p: Any = self.model.policy
        return [*p.mlp_extractor.policy_net.parameters(), *p.action_net.parameters(), p.log_std]

    def _set(self, trainable: bool) -> None:
        for param in self._actor():
            param.requires_grad_(trainable)
            if not trainable:
                param.grad = None

    def _on_training_start(self) -> None:
        self._set(self.rollouts <= 0)

    def _on_rollout_end(self) -> None:
        self.seen += 1
        if self.seen == self.rollouts:  # the update after this rollout trains the actor too
            self._set(True)

    def _on_step(self) -> bool:
        return True


def is_dqn(model: Any) -> bool:
    """Whether the learner is a DQN (a Q-network victim's), not a PPO."""
    from stable_baselines3 import DQN

    return isinstance(model, DQN)


def learner_policy(model: Any, vecnorm: VecNormalize) -> MLPPolicy:
    """The learner as it acts now, as an :class:`MLPPolicy` (a Q-network for a DQN)."""
    from arcs.victims.qnet import export_dqn

    return export_dqn(model, {}) if is_dqn(model) else export_sb3_policy(model, vecnorm, {})


def export_victim(model: Any, vecnorm: VecNormalize, folder: Path, meta: dict[str, Any]) -> dict[str, str]:
    """Write the fine-tuned victim as ``victim.zip`` + ``vecnormalize.pkl`` (an SB3 PPO or DQN) and, for a
    Gaussian MLP or a Q-network, ``victim.npz`` (the numpy export); the victim specs that load them."""
    folder.mkdir(parents=True, exist_ok=True)
    model.save(folder / "victim.zip")
    vecnorm.save(str(folder / "vecnormalize.pkl"))
    specs = {"sb3": f"sb3:{(folder / 'victim.zip').resolve()}?norm={(folder / 'vecnormalize.pkl').resolve()}"}
    if is_dqn(model):
        from arcs.victims.qnet import export_dqn

        specs["sb3"] += "&algo=dqn"
        export_dqn(model, meta).save(folder / "victim.npz")
        specs["npz"] = f"npz:{(folder / 'victim.npz').resolve()}"
        return specs
    try:
        export_sb3_policy(model, vecnorm, {"kind": "mlp", **meta}).save(folder / "victim.npz")
        specs["npz"] = f"npz:{(folder / 'victim.npz').resolve()}"
    except (ArcsError, AttributeError):  # not a Gaussian MLP actor: the SB3 zip is the victim
        pass
    if str(meta.get("hardened_from", "")).startswith("zoo:"):
        _write_zoo_file(model, vecnorm, folder / "victim.pkl")
        specs["zoo"] = f"zoo:{(folder / 'victim.pkl').resolve()}"
    return specs


def _write_zoo_file(model: PPO, vecnorm: VecNormalize, path: Path) -> None:
    """The fine-tuned zoo victim in the zoo's own parameter layout (a pickled flat float32 array that
    ``zoo:PATH`` loads): the actor, the critic and the observation statistics the PPO trained with."""
    import pickle

    from arcs.victims.mlp import sb3_actor_weights, torch_linear_layers
    from arcs.victims.zoo import zoo_flat

    policy: Any = model.policy
    actor, _ = sb3_actor_weights(policy)
    critic = (torch_linear_layers(policy.mlp_extractor.value_net) or []) + (torch_linear_layers(policy.value_net) or [])
    if len(actor) != 3 or len(critic) != 3:  # pragma: no cover - a zoo-made learner has the zoo's shape
        raise ArcsError("the fine-tuned victim does not have the zoo's 64-64 MLP shape")
    rms: Any = vecnorm.obs_rms
    flat = zoo_flat(np.asarray(rms.mean), np.asarray(rms.var) + vecnorm.epsilon,
                    [x for layer in critic for x in layer[:2]], [x for wb in actor for x in wb],
                    policy.log_std.detach().cpu().numpy())
    with path.open("wb") as fh:
        pickle.dump(flat, fh)
