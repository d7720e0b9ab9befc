#!/usr/bin/env bash
# Publish the CPU trot run (issue 14): curves, exported policy, sim2sim and gait-fidelity figures.
#   bash tools/cpu_trot_eval.sh logs/go1_gaits_flat/<run>
set -euo pipefail
RUN=${1:?run directory}; OUTD=docs/results/cpu_trot; POL=resources/policies/go1_trot_cpu
export OMP_NUM_THREADS=1
mkdir -p "$OUTD" "$POL"
CKPT=$(ls -t "$RUN"/*.pt | head -1)
echo "checkpoint: $CKPT"
python legged_gait/scripts/export_scalars.py "$RUN" --out "$OUTD" --tags Train/mean_episode_length \
  Train/mean_reward Gait_LinVelError/trot Episode_Reward/tracking_lin_vel Episode_Reward/tracking_ang_vel \
  Gait_Contact/trot Episode/termination_time_out Episode/termination_trunk_contact Loss/estimator \
  Curriculum/trot/max_vx Perf/collection_time Perf/learning_time
cp "$CKPT" "$POL/model.pt"; cp "$RUN/env.yaml" "$RUN/train.yaml" "$POL/"
python legged_gait/scripts/export_policy.py --checkpoint "$POL/model.pt" --out "$POL" --name policy
for v in 0.5 1.0; do
  python legged_gait/scripts/sim2sim.py --policy "$POL/policy.pt" --gait trot --freq 2.5 --command "$v,0,0" \
    --duration 10 --out "$OUTD/sim2sim_trot_v$v.json"
done
python legged_gait/scripts/evaluate.py --checkpoint "$POL/model.pt" --device cpu --tests fidelity --runs 1 \
  --seeds 1 --fidelity_duration_s 5 --out "$OUTD/eval"
python legged_gait/scripts/play.py --checkpoint "$POL/model.pt" --device cpu --schedule "trot:6" --freq 2.5 \
  --command 0.75,0,0 --plots "$OUTD/play"
