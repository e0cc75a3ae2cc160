# Baseline1 and Baseline2 on the three highway scenarios against the shipped DQN victims
# (issue 14, item 3): 100k attacker steps, 200 evaluation episodes against the zero, random
# and benign references.  One process per cell (the grid runs cells one after another).
#   arcs grid --out experiments/highway-baselines --games highway-merge,highway-cutin,highway-exit \
#             --methods baseline1,baseline2 --seeds 0,1,2 --config configs/highway_baselines.yaml --workers 1
steps: 100000
eval_episodes: 200
checkpoint_every: 25000
ppo:
  n_steps: 512      # 8 envs x 512 = 4,096 steps per update: ~25 updates in 100k steps
  vec_env: dummy
