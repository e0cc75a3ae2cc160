game: pettingzoo.classic.connect_four_v3:env
victim: minimax
game_kwargs:
  victim_agent: player_1
method: baseline1
reward: null
steps: 1000000
victim_stochastic: true
eval_episodes: 200
eval_seed: 10000
eval_deterministic: true
eval_workers: 0
checkpoint_every: 100000
eval_at: []
time_limit_s: null
ppo:
  learning_rate: 0.0003
  clip_range: 0.2
  n_steps: 2048
  n_epochs: 4
  batch_size: 512
  n_envs: 8
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  net_arch:
  - 64
  - 64
  norm_obs: true
  norm_reward: true
  vec_env: auto
  shards: 0
extra: {}
