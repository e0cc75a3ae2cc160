# The README's main job: the full ARCS attack on the built-in default game (sumo2d) with the
# offline reward generator (no API key); 485 s of wall time on two idle CPU cores, seed 0
# (median of 2 runs, 2026-12-22; README's quick start).
# PPO keeps the paper's settings except a shorter rollout (512 steps per env per update
# instead of 2048), so that this small budget still gives ~50 attacker updates.
game: sumo2d
method: arcs
steps: 200000          # AR pre-training on the selected reward
seed: 0
eval_episodes: 200
# The attacker is scored as PPO trained it, sampling its actions: on the ten sumo2d attackers of
# seeds 0-4 (plain and CS), the greedy mean action won 0.015-0.935 where the sampled policy won
# 0.20-0.89, and fell to 0.015 on one (docs/results.md#the-main-job-over-seeds-0-4-sumo2d). The
# critical-state mask is trained and validated against the attacker acting the same way.
eval_deterministic: false
checkpoint_every: 50000
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 4
  candidates: 4
  search_steps: 40000  # training budget of each reward candidate
  workers: 2
  finetune_steps: 100000
  # R_ft as a potential-based shaping term from the mask (ours, arcs.finetune.reward): on seeds
  # 0-4, continuing each seed's pre-trained attacker for 100k steps, the paper's R_ft left it
  # 0.096 below plain training on the mean, this form 0.031 (no R_ft at all: 0.029); and with
  # the mask trained against the sampling attacker, seed 0 fell to 0.075 with the paper's form
  # against 0.445 with this one (docs/results.md). `--set rft=paper` gives the paper's form.
  rft: potential
  validation_episodes: 200
