#!/usr/bin/env bash
# Evaluate (and publish) a GPU go1_gaits piece on a CPU: curves of every run directory given, the exported policy,
# sim2sim per gait at 2 and 4 Hz and 0.5 / 1 / 2 m/s (+ the gait generator at 1 m/s) with the table against issue 30's
# targets, the gait-fidelity table, the paper's agile / robust tables, and the README's play command (plots, video).
#   bash tools/gpu_gaits_eval.sh [earlier run directories or scalars.csv ...] RUN
# The newest checkpoint of RUN (or CKPT) is evaluated. OUTD (default docs/results/gpu_gaits) and POL (default
# resources/policies/go1_gaits) say where figures and checkpoint + exports go: point them elsewhere to evaluate a
# candidate without replacing the shipped policy. PLAY=0 skips the play video; TABLES=0 the agile / robust tables.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 [earlier runs ...] RUN" >&2; exit 2; }
RUN=${!#}; OUTD=${OUTD:-docs/results/gpu_gaits}; POL=${POL:-resources/policies/go1_gaits}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} MUJOCO_GL=${MUJOCO_GL:-osmesa}
mkdir -p "$OUTD" "$POL"
CKPT=${CKPT:-$(ls -t "$RUN"/*.pt | head -1)}
echo "checkpoint: $CKPT"
TAGS="Train/mean_episode_length Train/mean_reward Gait_LinVelError/walk Gait_LinVelError/trot Gait_LinVelError/pace
  Gait_LinVelError/pronk Gait_LinVelError/bound Gait_LinVelError/adaptive Gait_Contact/walk Gait_Contact/trot
  Gait_Contact/pace Gait_Contact/pronk Gait_Contact/bound CAMP/disc_accuracy_policy CAMP/style_reward
  Curriculum/terrain_level_mean Curriculum/terrain_level_stairs Curriculum/terrain_level_slope
  Curriculum/tracking_kernel_blend Episode/termination_time_out Perf/collection_time Perf/learning_time"
# shellcheck disable=SC2086
python -m legged_gait.scripts.export_scalars "$@" --out "$OUTD" --tags $TAGS
[ "$(realpath "$CKPT")" = "$(realpath -m "$POL/model.pt")" ] || cp "$CKPT" "$POL/model.pt"
cp "$RUN/env.yaml" "$RUN/train.yaml" "$POL/"
python -m legged_gait.scripts.export_policy --checkpoint "$POL/model.pt" --out "$POL" --name policy
for g in walk trot pace pronk bound; do
  for f in 2 4; do
    for v in 0.5 1.0 2.0; do
      python -m legged_gait.scripts.sim2sim --policy "$POL/policy.pt" --gait "$g" --freq "$f" --command "$v,0,0" \
        --duration 10 --out "$OUTD/sim2sim_${g}_f${f}_v$v.json" > /dev/null
    done
  done
done
python -m legged_gait.scripts.sim2sim --policy "$POL/policy.pt" --gait adaptive --command 1.0,0,0 --duration 10 \
  --out "$OUTD/sim2sim_adaptive_v1.0.json" > /dev/null
python -m legged_gait.scripts.sim2sim_table "$OUTD"/sim2sim_{walk,trot,pace,pronk,bound}_f*_v*.json \
  "$OUTD/sim2sim_adaptive_v1.0.json" > "$OUTD/sim2sim.md"
cat "$OUTD/sim2sim.md"
python -m legged_gait.scripts.evaluate --checkpoint "$POL/model.pt" --device cpu --tests fidelity --runs 1 \
  --seeds 1 --fidelity_duration_s 5 --out "$OUTD/eval"
if [ "${TABLES:-1}" = 1 ]; then  # the paper's protocol: 5 runs x 5 seeds (agile), 5 runs per robust cell
  python -m legged_gait.scripts.evaluate --checkpoint "$POL/model.pt" --device cpu --tests agile robust \
    --out "$OUTD/eval_tables"
fi
if [ "${PLAY:-1}" = 1 ]; then  # the README's play command (its stdout, the per-segment gait measurement, is play.json)
  mkdir -p "$OUTD/play"
  python -m legged_gait.scripts.play --checkpoint "$POL/model.pt" --device cpu --terrain flat \
    --schedule "walk:2,trot:2,pace:2,pronk:2,bound:2,adaptive:2" --command 1,0,0 --plots "$OUTD/play" \
    --video "$OUTD/play/gaits.mp4" > "$OUTD/play/play.json"
fi
