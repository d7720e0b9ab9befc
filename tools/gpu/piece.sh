#!/usr/bin/env bash
# One training piece on the GPU machine (issue 22), inside one device call: run from the repo root there after
#   bash .gpu/sN/keep && export PYTHONPATH=/tmp/gpusite:$PWD
# Usage: bash tools/gpu/piece.sh SECONDS RESUME [overrides...]
#   SECONDS  wall-clock budget of this call's training (SIGINT at the end: the runner saves interrupted_model_<it>.pt)
#   RESUME   a checkpoint to resume with the task's current config (--fresh_config), or "auto": the newest checkpoint
#            under /tmp/logs from an earlier call on this warm machine (its run's configs)
#   TRAIN_ENVS (env var, default 4096), TASK (default go1_gaits), COMMAND_GRIDS (checkpoint|initial, default initial for
#   a RESUME path: the recipe of docs/training.md "What a resume trains", with the 500-iteration kernel blend below),
#   FRESH_CONFIG=0: resume a RESUME path with its run's configs and curriculum state instead (env.yaml / train.yaml
#   beside it), as a later piece of the same run
# Writes under $OUT: gpu.txt, train.log, run.tgz (configs + TensorBoard events), model.pt (the newest checkpoint).
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
TOTAL=${1:?seconds}; RESUME=${2:?resume}; shift 2
export PYTHONUNBUFFERED=1 MUJOCO_GL=egl
T0=$SECONDS
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee -a "$OUT/gpu.txt"
args=(--num_envs "${TRAIN_ENVS:-4096}" --max_iterations 100000 --log_root /tmp/logs --run_name piece)
if [[ "$RESUME" == auto ]]; then
  RESUME=$(ls -t /tmp/logs/*/*/*.pt 2>/dev/null | head -1)
  [[ -n "$RESUME" ]] || { echo "no checkpoint under /tmp/logs" | tee -a "$OUT/gpu.txt"; exit 1; }
  args+=(--resume "$RESUME")
elif [[ "${FRESH_CONFIG:-1}" == 0 ]]; then  # the checkpoint's own run: its configs and curriculum state
  args+=(--resume "$RESUME")
else
  args+=(--task "${TASK:-go1_gaits}" --resume "$RESUME" --fresh_config --command_grids "${COMMAND_GRIDS:-initial}")
fi
[[ $# -gt 0 ]] && args+=(--set "$@")
echo "train.py ${args[*]}" | tee -a "$OUT/gpu.txt"
(sleep 120; nvidia-smi --query-gpu=memory.used,utilization.gpu --format=csv,noheader \
  | sed 's/^/at 120 s: memory.used, util: /' >>"$OUT/gpu.txt") &
TRAIN_S=$((TOTAL - (SECONDS - T0) - 25))
timeout -s INT "$TRAIN_S" python legged_gait/scripts/train.py "${args[@]}" >"$OUT/train.log" 2>&1
echo "train.py exit $? after $((SECONDS - T0)) s" | tee -a "$OUT/gpu.txt"
run=$(ls -dt /tmp/logs/*/*/ | head -1)
last=$(ls -t "$run"*.pt 2>/dev/null | head -1)
[[ -n "$last" ]] && cp "$last" "$OUT/model.pt" && echo "checkpoint $last" | tee -a "$OUT/gpu.txt"
tar czf "$OUT/run.tgz" --exclude='*.pt' -C "$(dirname "$run")" "$(basename "$run")"
grep -E "Learning iteration|Iteration time|Mean episode length|Mean reward|terrain_level_mean|Total steps" \
  "$OUT/train.log" | tail -8
