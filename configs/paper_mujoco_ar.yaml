# The paper-games AR runs (issue 14, docs/results/README.md): AR against the zoo v1 victims of
# You-Shall-Not-Pass and Kick-and-Defend, with a reduced offline reward search (2 rounds x 2
# candidates x 100k steps, the offline generator, no API key) and then 2M steps on the selected
# reward, the same budget and PPO settings as the Baseline1/Baseline2 cells of configs/paper_mujoco.yaml.
#   ARCS_ZOO_DIR=../shared/zoo arcs grid --out experiments/paper-games --games you-shall-not-pass,kick-and-defend \
#       --methods ar --seeds 0 --config configs/paper_mujoco_ar.yaml --workers 1
# A killed grid resumes: finished search candidates and the pre-training's last checkpoint are kept.
steps: 2000000
eval_episodes: 200
checkpoint_every: 98304
extra:
  llm: offline
  rounds: 2
  candidates: 2
  search_steps: 100000
  workers: 2
