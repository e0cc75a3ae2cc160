steps: 100000
eval_episodes: 200
ppo:
  n_steps: 512
extra:
  finetune_steps: 50000
  validation_episodes: 200
  validation_doses: false
