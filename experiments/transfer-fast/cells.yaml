steps: 100000
eval_episodes: 200
ppo:
  n_steps: 512
