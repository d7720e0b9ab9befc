#!/usr/bin/env bash
# GPU bring-up experiment (issue 11), one device call: run from the repo root on the GPU machine after
# `bash .gpu/p2/install-on-device && export PYTHONPATH=/tmp/gpusite:$PWD`.
#   [TASK=go1_gaits] [TRAIN_SET="k=v ..."] bash tools/gpu/bringup.sh BENCH(0|1|2) TOTAL_SECONDS [RESUME_CKPT|auto]
# BENCH=1 runs the benchmarks first; training gets whatever is left of TOTAL_SECONDS (minus 40 s to pack up).
# Writes everything under $OUT: bench.jsonl (benchmark JSON lines), profile.txt, train.log, run.tgz.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
BENCH=${1:-1}; TOTAL=${2:-560}; RESUME=${3:-}; T0=$SECONDS
export PYTHONUNBUFFERED=1 MUJOCO_GL=egl
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/gpu.txt"
B=legged_gait/scripts/benchmark.py
if [[ "$BENCH" == 1 ]]; then
  # bare mujoco-warp (shared/gpu/bare_physics.py, carried as .gpu/bare_physics.py) and the wrapper, same card
  python .gpu/bare_physics.py resources/robots/go1/go1.xml --nworld 4096 8192 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B physics --nworld 4096 8192 --graph on --steps 200 --native_seconds 1 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B physics --nworld 4096 --graph off --steps 50 --native_seconds 1 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B env --task go1_gaits_flat --num_envs 4096 8192 --steps 200 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B env --task go1_gaits_flat --num_envs 4096 --steps 50 --set sim.graph_env_step=false >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B profile --task go1_gaits_flat --num_envs 4096 --steps 10 --top 30 >>"$OUT/bench.jsonl" 2>"$OUT/profile.txt"
  echo "bench done at $((SECONDS - T0)) s" | tee -a "$OUT/gpu.txt"
elif [[ "$BENCH" == 2 ]]; then  # short: the figures that matter most when device time is scarce
  python .gpu/bare_physics.py resources/robots/go1/go1.xml --nworld 4096 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B physics --nworld 4096 --graph on --steps 200 --native_seconds 0.5 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B env --task go1_gaits_flat --num_envs 4096 --steps 200 >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  python $B env --task go1_gaits_flat --num_envs 4096 --steps 50 --set sim.graph_env_step=false >>"$OUT/bench.jsonl" 2>>"$OUT/bench.err"
  echo "bench done at $((SECONDS - T0)) s" | tee -a "$OUT/gpu.txt"
fi
TRAIN_S=$((TOTAL - (SECONDS - T0) - 40))
echo "training for $TRAIN_S s" | tee -a "$OUT/gpu.txt"
if [[ "$TRAIN_S" -gt 0 ]]; then
  # TASK / TRAIN_SET (space-separated key=value overrides) from the caller's environment
  args=(--task "${TASK:-go1_gaits}" --num_envs 4096 --max_iterations 5000 --log_root /tmp/logs --run_name gpu)
  [[ -n "${TRAIN_SET:-}" ]] && args+=(--set $TRAIN_SET)
  if [[ "$RESUME" == auto ]]; then RESUME=$(ls -t /tmp/logs/${TASK:-go1_gaits}/*/*.pt 2>/dev/null | head -1); fi
  [[ -n "$RESUME" ]] && args+=(--resume "$RESUME") && echo "resuming $RESUME" | tee -a "$OUT/gpu.txt"
  (sleep 90; nvidia-smi --query-gpu=memory.used --format=csv,noheader | sed 's/^/training memory.used: /' >>"$OUT/gpu.txt") &
  timeout -s INT "$TRAIN_S" python legged_gait/scripts/train.py "${args[@]}" >"$OUT/train.log" 2>&1
  run=$(ls -dt /tmp/logs/${TASK:-go1_gaits}/*/ | head -1)
  tar czf "$OUT/run.tgz" -C "$(dirname "$run")" "$(basename "$run")"
  grep -E "Learning iteration|Computation|Iteration time|Mean episode length|Mean reward" "$OUT/train.log" | tail -12
fi
grep -h '"env_steps_per_s"\|"physics_steps_per_s"\|syncs_per_step' "$OUT/bench.jsonl" 2>/dev/null | head -40
