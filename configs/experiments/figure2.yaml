description: AR against both baselines, learning curves (the paper's Figure 2)
variants:
  fast:
    games: [sumo2d, pass2d]
    methods: [baseline1, baseline2, ar]
    seeds: [0, 1, 2]
    workers: 2
    settings:
      steps: 150000
      eval_episodes: 200
      ppo: {n_steps: 512}
      extra: {llm: offline, rounds: 2, candidates: 2, search_steps: 25000, workers: 1}
  paper:
    games: [sumo-humans, you-shall-not-pass, kick-and-defend, highway-merge, highway-exit, highway-cutin]
    methods: [baseline1, baseline2, ar]
    seeds: [0, 1, 2]
    workers: 8
    settings:
      steps: 10000000
      eval_episodes: 500
      checkpoint_every: 500000
      extra: {llm: offline, rounds: 4, candidates: 4, search_steps: 1000000, workers: 4}
