# The six methods on pass2d at 50k + 25k steps (docs/results.md): the budget of the first round,
# where Baseline2 reached 0.96 at 75k; each CS cell pre-trains for `steps`, then trains
# `finetune_steps` more plainly or with critical-state fine-tuning (7 attacker updates: K = 3).
steps: 50000
eval_episodes: 200
checkpoint_every: 25000
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 4
  candidates: 4
  search_steps: 25000
  workers: 1
  finetune_steps: 25000
  mask_refit_updates: 10
  validation_episodes: 200
