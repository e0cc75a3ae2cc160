# Per-game defaults of baseline2 (rl-zoo style): typed defaults < this file < --config < flags < --set.
# Games not listed use the paper's settings (arcs.config.PPOConfig: 8 envs x 2048 steps per update).
# The built-in games run budgets of 10^5 steps, where 2048 steps per env per update would give
# only a handful of updates: 512 gives ~50 per 200k steps (the setting of every built-in result
# in docs/results.md).
sumo2d:
  ppo: {n_steps: 512}
pass2d:
  ppo: {n_steps: 512}
