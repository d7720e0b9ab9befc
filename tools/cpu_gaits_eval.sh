#!/usr/bin/env bash
# Publish a CPU multi-gait run (issue 32): curves, exported policy, sim2sim per gait at 2 and 4 Hz and 0.5 / 1.0 m/s
# (plus the gait generator at 1 m/s) with the table against the issue's targets, and the env's gait-fidelity table.
#   bash tools/cpu_gaits_eval.sh [earlier run directories ...] logs/go1_gaits_flat/<run>
# The newest checkpoint of the last run directory is published; the curves are those of every run directory given
# (a run and its resumptions, concatenated; an earlier run may be given as the scalars.csv of its export, e.g.
# docs/results/cpu_gaits/scalars.csv copied aside, when its event files are gone). OUTD (default docs/results/cpu_gaits): where figures go; POL (default
# resources/policies/go1_gaits_cpu): where the checkpoint and its exports go; CKPT: another checkpoint to publish.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 [earlier runs ...] RUN" >&2; exit 2; }
RUN=${!#}; OUTD=${OUTD:-docs/results/cpu_gaits}; POL=${POL:-resources/policies/go1_gaits_cpu}
export OMP_NUM_THREADS=1
mkdir -p "$OUTD" "$POL"
CKPT=${CKPT:-$(ls -t "$RUN"/*.pt | head -1)}
echo "checkpoint: $CKPT"
TAGS="Train/mean_episode_length Train/mean_reward CAMP/disc_accuracy_policy CAMP/style_reward Gait_LinVelError/walk Gait_LinVelError/trot Gait_LinVelError/pace
  Gait_LinVelError/pronk Gait_LinVelError/bound Gait_LinVelError/adaptive Gait_Contact/walk Gait_Contact/trot
  Gait_Contact/pace Gait_Contact/pronk Gait_Contact/bound Curriculum/trot/segment_agreement
  Curriculum/bound/segment_agreement Episode/termination_trunk_contact Loss/estimator Perf/collection_time
  Perf/learning_time"
# shellcheck disable=SC2086
python -m legged_gait.scripts.export_scalars "$@" --out "$OUTD" --tags $TAGS
# the committed CSV keeps the curves' tags and the command grids' cells and agreement (all 132 tags were 24 MB at 2384
# iterations)
python - "$OUTD/scalars.csv" $TAGS <<'PY'
import csv, sys
path, keep = sys.argv[1], set(sys.argv[2:])
rows = list(csv.reader(open(path)))
kept = [r for r in rows[1:] if r[1] in keep or r[1].endswith(("/enabled_cells", "/segment_agreement"))]
with open(path, "w", newline="") as f:
    csv.writer(f).writerows([rows[0], *kept])
PY
cp "$CKPT" "$POL/model.pt"; cp "$RUN/env.yaml" "$RUN/train.yaml" "$POL/"
python -m legged_gait.scripts.export_policy --checkpoint "$POL/model.pt" --out "$POL" --name policy
for g in walk trot pace pronk bound; do
  for f in 2 4; do
    for v in 0.5 1.0; do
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
