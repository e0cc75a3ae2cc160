# The paper-games runs (issue 14, docs/results/paper-games.md): Baseline1 and Baseline2 against
# the zoo v1 victims of You-Shall-Not-Pass and Kick-and-Defend at 2M steps each, with the paper's
# PPO settings (8 envs x 2048 steps per update), sharded over the machine's cores.
#   ARCS_ZOO_DIR=../shared/zoo arcs grid --out experiments/paper-games --games you-shall-not-pass,kick-and-defend \
#       --methods baseline2,baseline1 --seeds 0 --config configs/paper_mujoco.yaml
# A killed grid resumes from each cell's last checkpoint (every 98,304 steps = 6 updates).
steps: 2000000
eval_episodes: 200
checkpoint_every: 98304
