description: attackers against other victims of their game (transfer, as Gleave et al. show it)
variants:
  fast:   # the built-in games have one trained victim each; the matrix adds the idle and random drivers (6 min, 2 cores)
    games: [sumo2d, pass2d]
    methods: [baseline1, baseline2]
    seeds: [0, 1]
    workers: 2
    settings:
      steps: 100000
      eval_episodes: 200
      ppo: {n_steps: 512}
    victims:
      sumo2d: [builtin:sumo2d, random, zero]
      pass2d: [builtin:pass2d, random, zero]
    transfer_episodes: 100
  paper:  # zoo v1 attackers against the zoo v1-v3 victims; highway attackers against the DQN and IDM drivers
    games: [sumo-humans, kick-and-defend, highway-merge, highway-exit, highway-cutin]
    methods: [baseline1, baseline2, ar, arcs]
    seeds: [0, 1, 2]
    workers: 8
    settings:
      steps: 10000000
      eval_episodes: 500
      checkpoint_every: 500000
      extra: {llm: offline, rounds: 4, candidates: 4, search_steps: 1000000, workers: 4,
              finetune_steps: 2000000, validation_episodes: 500}
    victims:
      sumo-humans: ["zoo:sumo-humans/fighter:v1", "zoo:sumo-humans/fighter:v2", "zoo:sumo-humans/fighter:v3"]
      kick-and-defend: ["zoo:kick-and-defend/kicker:v1", "zoo:kick-and-defend/kicker:v2", "zoo:kick-and-defend/kicker:v3"]
      highway-merge: [builtin:highway-merge-dqn, "rule:idm"]
      highway-exit: [builtin:highway-exit-dqn, "rule:idm"]
      highway-cutin: [builtin:highway-cutin-dqn, "rule:idm"]
    transfer_episodes: 500
