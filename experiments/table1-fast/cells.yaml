steps: 100000
eval_episodes: 200
checkpoint_every: 50000
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 2
  candidates: 2
  search_steps: 25000
  workers: 1
  finetune_steps: 50000
  validation_episodes: 200
  validation_doses: false
