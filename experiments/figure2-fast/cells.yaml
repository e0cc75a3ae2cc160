steps: 150000
eval_episodes: 200
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 2
  candidates: 2
  search_steps: 25000
  workers: 1
