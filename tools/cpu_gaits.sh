#!/usr/bin/env bash
# The CPU multi-gait run of issue 32 (docs/results/cpu_gaits/): go1_gaits_flat with all five common gaits at 2-4 Hz
# (walk at phi_stance 0.75, trot / pace / bound at 0.5, pronk at 0.5 for 3-4 Hz and 0.375 / 0.625 at 2 Hz: the CAMP
# dataset has no pronk clip at 2 Hz / 0.5) plus the adaptive group (gait generator), the CAMP style reward on with a
# CPU-sized discriminator batch, the mirror loss, the gait-adherence gate; native MuJoCo backend, one torch thread in
# the rollout and two in the update, a discriminator step every second mini-batch and the mirror loss on a quarter of
# each mini-batch (the learning phase 2.3 x faster: docs/results/cpu_gaits/README.md "CPU speed"; pieces 1-3 ran
# without these three).
#   bash tools/cpu_gaits.sh MAX_ITERATIONS [extra train.py args, e.g. --resume CKPT]
# GAITS: the common group's gait list (default [walk,trot,pace,pronk,bound]); a gait listed twice is drawn twice as
# often, e.g. GAITS=[walk,walk,trot,pace,pace,pronk,bound,bound] for more samples of the gaits that miss their pattern
# Pieces resume the newest committed checkpoint (resources/policies/go1_gaits_cpu/model.pt) with their own configs:
#   bash tools/cpu_gaits.sh 300 --resume resources/policies/go1_gaits_cpu/model.pt
# A resume takes the run's configs (env.yaml / train.yaml beside the checkpoint, or the ones saved in it); the --set
# below then re-applies the recipe on top.
# The tracking-kernel curriculum is scaled to the CPU's sample count: the task's blend (iterations 300-1000) is set for
# 4096 envs; with 512 envs the same number of samples takes 8 x the iterations (2400-8000, in policy steps x 24). The
# first pieces (iterations 0-396) ran with the task's blend.
set -euo pipefail
ITERS=${1:-300}; shift || true
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}  # small ops: intra-op threads only add overhead on a small, shared CPU
GRID='{walk: [[0.75,2.0],[0.75,3.0],[0.75,4.0]], trot: [[0.5,2.0],[0.5,3.0],[0.5,4.0]], pace: [[0.5,2.0],[0.5,3.0],[0.5,4.0]], pronk: [[0.375,2.0],[0.625,2.0],[0.5,3.0],[0.5,4.0]], bound: [[0.5,2.0],[0.5,3.0],[0.5,4.0]]}'
exec python legged_gait/scripts/train.py --task go1_gaits_flat --device cpu --num_envs "${NUM_ENVS:-512}" \
  --max_iterations "$ITERS" --run_name "${RUN_NAME:-cpu_gaits}" --set \
  "env.gait.condition_grid=$GRID" env.gait.height_range=[0.26,0.32] env.gait.standing_prob=0.05 \
  env.common_fraction=0.75 env.commands.init_vx=[-0.5,1.5] \
  algorithm.camp.batch_size=256 algorithm.camp.replay_buffer_size=20000 \
  env.rewards.terms.tracking_lin_vel.anneal_steps=[57600,192000] \
  env.rewards.terms.tracking_ang_vel.anneal_steps=[57600,192000] \
  algorithm.symmetry.mirror_loss_coef="${MIRROR:-5.0}" runner.save_interval=25 \
  algorithm.update_threads="${UPDATE_THREADS:-2}" algorithm.camp.disc_step_interval=2 \
  algorithm.symmetry.mirror_loss_fraction=0.25 "env.gait.common_gaits=${GAITS:-[walk,trot,pace,pronk,bound]}" "$@"
