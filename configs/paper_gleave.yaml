# The paper games in Gleave et al.'s setting (issue 26, docs/results.md#the-paper-games-in-gleaves-setting):
# Baseline1 and AR against the *stochastic* zoo v1 victims (the victims' own sampled actions, as
# Gleave et al. attacked them), 10M steps on You-Shall-Not-Pass, with Gleave's PPO (8 envs x 2048
# steps, 4 minibatches of 4096, 4 epochs, lr 3e-4, no entropy bonus, observations and rewards
# normalised). The attacker is kept and evaluated on 200 episodes at 1M, 2M and
# 5M steps (milestones/step_N/eval.json); the final attacker is the run's eval.json.
#   ARCS_ZOO_DIR=../shared/zoo arcs grid --out experiments/paper-games-gleave --games you-shall-not-pass \
#       --methods baseline1,ar --seeds 0,1,2 --config configs/paper_gleave.yaml
# A killed grid resumes from each cell's last checkpoint (every 262,144 steps = 16 updates).
steps: 10000000
victim_stochastic: true
eval_episodes: 200
checkpoint_every: 262144
eval_at: [1000000, 2000000, 5000000]
ppo: {batch_size: 4096}
extra:
  # AR's reduced offline search (as configs/paper_mujoco_ar.yaml); Baseline1 skips these keys
  llm: offline
  rounds: 2
  candidates: 2
  search_steps: 100000
  workers: 2
