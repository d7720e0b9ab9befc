#!/usr/bin/env bash
# The CPU trot run of issue 14 (docs/results/cpu_trot/): go1_gaits_flat, trot only, CAMP style reward off,
# native MuJoCo backend, 2 cores, mirror loss 5 (the shipped go1_trot_cpu, docs/results/cpu_trot/README.md). Usage: bash tools/cpu_trot.sh MAX_ITERATIONS [extra train.py args]
set -euo pipefail
ITERS=${1:-400}; shift || true
export OMP_NUM_THREADS=1  # one torch thread: on a small or shared CPU, intra-op threads slow the small ops down
exec python legged_gait/scripts/train.py --task go1_gaits_flat --device cpu --num_envs 512 \
  --max_iterations "$ITERS" --run_name cpu_trot --set \
  env.gait.common_gaits=[trot] env.gait.freq_range=[2.0,3.0] env.gait.stance_range=[0.45,0.55] \
  env.gait.height_range=[0.26,0.32] env.gait.standing_prob=0.05 env.common_fraction=0.75 \
  env.commands.init_vx=[-0.5,1.5] \
  algorithm.camp.style_reward_weight=0.0 algorithm.camp.batch_size=256 algorithm.camp.replay_buffer_size=20000 \
  algorithm.symmetry.mirror_loss_coef=5.0 runner.save_interval=25 "$@"
