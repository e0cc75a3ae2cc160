# The budget of the six-method comparison on pass2d (docs/results.md): 25k pre-training steps,
# below the point where Baseline2 saturates (it reaches 0.96 by 50k), so the methods can differ.
# Every cell pre-trains for `steps`, then trains `finetune_steps` more either plainly or with
# critical-state fine-tuning, so each CS cell yields a method at two budgets and its CS variant.
# PPO: the paper's settings except 512 rollout steps per env per update (4096 per update).
# 12.5k fine-tuning steps are 4 attacker updates: K is lowered to 2 (two re-fits, plus the final
# one against the final attacker), each re-fit 10 mask updates.
steps: 25000
eval_episodes: 200
checkpoint_every: 25000
ppo:
  n_steps: 512
extra:
  llm: offline
  rounds: 4
  candidates: 4
  search_steps: 10000
  workers: 1
  finetune_steps: 12500
  mask_refit_updates: 10
  validation_episodes: 200
