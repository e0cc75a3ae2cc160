description: attack success of the six methods per game (the paper's Table 1)
variants:
  fast:   # the built-in games on a 2-core machine: 61 min of wall time, 2026-12-15, cores shared with other jobs
    games: [sumo2d, pass2d]
    methods: [baseline1, baseline1cs, baseline2, baseline2cs, ar, arcs]
    seeds: [0, 1, 2]
    workers: 2
    settings:
      steps: 100000          # pre-training (CS methods then train finetune_steps more, plainly and with CS)
      eval_episodes: 200
      checkpoint_every: 50000
      ppo: {n_steps: 512}
      extra: {llm: offline, rounds: 2, candidates: 2, search_steps: 25000, workers: 1,
              finetune_steps: 50000, validation_episodes: 200, validation_doses: false}
  paper:  # the paper's games and settings (PPO 8 envs x 2048 steps; 4 rounds x 4 candidates), for a cluster
    games: [sumo-humans, you-shall-not-pass, kick-and-defend, highway-merge, highway-exit, highway-cutin]
    methods: [baseline1, baseline1cs, baseline2, baseline2cs, ar, arcs]
    seeds: [0, 1, 2]
    workers: 8
    settings:
      steps: 10000000
      eval_episodes: 500
      checkpoint_every: 500000
      extra: {llm: offline, rounds: 4, candidates: 4, search_steps: 1000000, workers: 4,
              finetune_steps: 2000000, validation_episodes: 500}
