"""PPO's update split between the actor and the critic on two threads (their networks are separate):
ms per minibatch of the actor's and the critic's forward and backward passes alone, on two threads
at once, and one after the other, over 32 minibatches of one rollout (docs/results.md#speed).

    ARCS_ZOO_DIR=../shared/zoo python experiments/speed-probes/update_split.py you-shall-not-pass
"""

import sys
import threading
import time

import torch
import torch.nn.functional as F
from stable_baselines3.common.utils import configure_logger

from arcs.config import PPOConfig
from arcs.train.attacker_env import EnvSpec
from arcs.train.ppo import make_vec_env, new_model, normalise

if __name__ == "__main__":
    torch.set_num_threads(1)
    game = sys.argv[1] if len(sys.argv) > 1 else "sumo2d"
    ppo = PPOConfig(vec_env="dummy")
    venv = make_vec_env(EnvSpec(game, reward="sparse"), ppo, 0)
    model = new_model(normalise(venv, ppo), ppo, 0, None)
    model._setup_learn(ppo.n_steps * ppo.n_envs, None)
    model.set_logger(configure_logger(0, None, "", False))
    model.collect_rollouts(model.env, model._init_callback(None), model.rollout_buffer, ppo.n_steps)
    pol = model.policy
    batches = list(model.rollout_buffer.get(ppo.batch_size))[:32]

    def actor(rd):
        dist = pol._get_action_dist_from_latent(pol.mlp_extractor.forward_actor(rd.observations))
        lp = dist.log_prob(rd.actions)
        adv = (rd.advantages - rd.advantages.mean()) / (rd.advantages.std() + 1e-8)
        ratio = torch.exp(lp - rd.old_log_prob)
        loss = -torch.min(adv * ratio, adv * torch.clamp(ratio, 0.8, 1.2)).mean() - 0.0 * dist.entropy().mean()
        loss.backward()

    def critic(rd):
        v = pol.value_net(pol.mlp_extractor.forward_critic(rd.observations)).flatten()
        (0.5 * F.mse_loss(rd.returns, v)).backward()

    def both_threads(rd):
        th = threading.Thread(target=critic, args=(rd,))
        th.start()
        actor(rd)
        th.join()

    def serial(rd):
        actor(rd)
        critic(rd)

    for f in (actor, critic, both_threads, serial):
        t = time.perf_counter()
        for rd in batches:
            f(rd)
        print(f"{game} {f.__name__}: {1e3 * (time.perf_counter() - t) / len(batches):.2f} ms per minibatch")
