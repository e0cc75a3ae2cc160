description: victim failure under no, random and critical perturbation (the paper's Table 2), from the CS cells' mask validation
variants:
  fast:
    games: [sumo2d, pass2d]
    methods: [baseline2cs]
    seeds: [0, 1, 2]
    workers: 2
    settings:
      steps: 100000
      eval_episodes: 200
      ppo: {n_steps: 512}
      extra: {finetune_steps: 50000, validation_episodes: 200, validation_doses: false}
  paper:
    games: [sumo-humans, you-shall-not-pass, kick-and-defend, highway-merge, highway-exit, highway-cutin]
    methods: [baseline2cs]
    seeds: [0, 1, 2]
    workers: 8
    settings:
      steps: 10000000
      eval_episodes: 500
      checkpoint_every: 500000
      extra: {finetune_steps: 2000000, validation_episodes: 500}
