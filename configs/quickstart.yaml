# The README's main job: the full ARCS attack on the built-in default game (sumo2d) with the
# offline reward generator (no API key); 313 s of wall time on two idle CPU cores, seed 0
# (2026-12-15; README's quick start).
# PPO keeps the paper's settings except a shorter rollout (512 steps per env per update
# instead of 2048), so that this small budget still gives ~50 attacker updates.
game: sumo2d
method: arcs
steps: 200000          # AR pre-training on the selected reward
seed: 0
eval_episodes: 200
checkpoint_every: 50000
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 4
  candidates: 4
  search_steps: 40000  # training budget of each reward candidate
  workers: 2
  finetune_steps: 100000
  validation_episodes: 200
