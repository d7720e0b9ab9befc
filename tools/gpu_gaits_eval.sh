#!/usr/bin/env bash
# Publish a GPU go1_gaits run: curves, exported policy, sim2sim per gait, gait fidelity (all gaits), play plots+video.
#   bash tools/gpu_gaits_eval.sh <checkpoint.pt> <run dir with env.yaml/train.yaml/events> [<earlier run dir> ...]
set -euo pipefail
CKPT=${1:?checkpoint}; RUN=${2:?run directory}; shift 2
OUTD=docs/results/gpu_gaits; POL=resources/policies/go1_gaits
export OMP_NUM_THREADS=1 MUJOCO_GL=${MUJOCO_GL:-osmesa}
mkdir -p "$OUTD" "$POL"
for r in "$@" "$RUN"; do  # the curves of every segment of the run (resumed runs are new run directories)
  python legged_gait/scripts/export_scalars.py "$r" --out "$OUTD/$(basename "$r")" --tags Train/mean_episode_length \
    Train/mean_reward Gait_LinVelError/walk Gait_LinVelError/trot Gait_LinVelError/pace Gait_LinVelError/pronk \
    Gait_LinVelError/bound Gait_LinVelError/adaptive Gait_Contact/trot Gait_Contact/bound \
    Episode/termination_time_out CAMP/disc_accuracy_expert CAMP/disc_accuracy_policy CAMP/style_reward \
    Curriculum/trot/max_vx Curriculum/trot/segment_pass_rate Curriculum/terrain_level_mean \
    Curriculum/terrain_level_stairs Curriculum/terrain_level_slope Curriculum/terrain_promoted \
    Curriculum/terrain_demoted Curriculum/tracking_kernel_blend Perf/collection_time Perf/learning_time || true
done
cp "$CKPT" "$POL/model.pt"; cp "$RUN/env.yaml" "$RUN/train.yaml" "$POL/"
python legged_gait/scripts/export_policy.py --checkpoint "$POL/model.pt" --out "$POL" --name policy
for g in walk trot pace pronk bound adaptive; do
  python legged_gait/scripts/sim2sim.py --policy "$POL/policy.pt" --gait "$g" --freq 2 --command "1.0,0,0" \
    --duration 10 --out "$OUTD/sim2sim_${g}_v1.0.json" || true
done
python legged_gait/scripts/evaluate.py --checkpoint "$POL/model.pt" --device cpu --tests fidelity --runs 1 \
  --seeds 1 --fidelity_duration_s 5 --out "$OUTD/eval"
# the README's play command (its stdout, the per-segment gait measurement, is play.json)
python legged_gait/scripts/play.py --checkpoint "$POL/model.pt" --device cpu --terrain flat \
  --schedule "walk:2,trot:2,pace:2,pronk:2,bound:2,adaptive:2" --command 1,0,0 --plots "$OUTD/play" \
  --video "$OUTD/play/gaits.mp4" > "$OUTD/play/play.json"
