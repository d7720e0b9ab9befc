#!/usr/bin/env bash
# Publish the CPU trot run (issues 14, 21): curves, exported policy, sim2sim and gait-fidelity figures.
#   bash tools/cpu_trot_eval.sh [earlier run directories ...] logs/go1_gaits_flat/<run>
# The newest checkpoint of the last run directory is shipped; the curves are those of every run directory given,
# in order (a run and its resumptions, concatenated). OUTD (default docs/results/cpu_trot): where figures go;
# POL (default resources/policies/go1_trot_cpu): where the checkpoint and its exports go.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 [earlier runs ...] RUN" >&2; exit 2; }
RUN=${!#}; OUTD=${OUTD:-docs/results/cpu_trot}; POL=${POL:-resources/policies/go1_trot_cpu}
export OMP_NUM_THREADS=1
mkdir -p "$OUTD" "$POL"
CKPT=$(ls -t "$RUN"/*.pt | head -1)
echo "checkpoint: $CKPT"
TAGS="Train/mean_episode_length Train/mean_reward Gait_LinVelError/trot Episode_Reward/tracking_lin_vel
  Episode_Reward/tracking_ang_vel Gait_Contact/trot Episode/termination_time_out Episode/termination_trunk_contact
  Loss/estimator Curriculum/trot/max_vx Perf/collection_time Perf/learning_time"
# shellcheck disable=SC2086
python -m legged_gait.scripts.export_scalars "$@" --out "$OUTD" --tags $TAGS
cp "$CKPT" "$POL/model.pt"; cp "$RUN/env.yaml" "$RUN/train.yaml" "$POL/"
python -m legged_gait.scripts.export_policy --checkpoint "$POL/model.pt" --out "$POL" --name policy
for f in 2 3; do
  for v in 0.5 1.0; do
    python -m legged_gait.scripts.sim2sim --policy "$POL/policy.pt" --gait trot --freq "$f" --command "$v,0,0" \
      --duration 10 --out "$OUTD/sim2sim_trot_f${f}_v$v.json"
  done
done
python -m legged_gait.scripts.evaluate --checkpoint "$POL/model.pt" --device cpu --tests fidelity --runs 1 \
  --seeds 1 --fidelity_duration_s 5 --out "$OUTD/eval"
python -m legged_gait.scripts.play --checkpoint "$POL/model.pt" --device cpu --schedule "trot:6" --freq 2.5 \
  --command 0.75,0,0 --plots "$OUTD/play"
