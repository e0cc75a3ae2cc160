# The budget of the six-method comparison on sumo2d (docs/results.md):
# Every cell pre-trains for `steps`, then trains `finetune_steps` more either plainly or with
# critical-state fine-tuning, so each cell yields a method at two budgets and its CS variant.
# PPO: the paper's settings except 512 rollout steps per env per update (4096 per update).
steps: 100000
eval_episodes: 200
checkpoint_every: 50000
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 4
  candidates: 4
  search_steps: 25000
  workers: 1
  finetune_steps: 50000
  validation_episodes: 200
