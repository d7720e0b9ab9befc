#!/usr/bin/env bash
# Issue 23 throughput measurement in ONE device call (<= 9 min), every figure on the same card. Run from the repo root
# on the GPU machine with PYTHONPATH already set to the packages, .gpu/bare_physics.py (= shared/gpu/bare_physics.py)
# carried along:   bash tools/gpu/throughput.sh [BUDGET_S=480]
#
# Stages, most important first; one is skipped when less than its estimate is left of the budget, and none runs past
# it (timeout -s INT):
#   1 bare mujoco-warp vs BatchSim (4096/8192; the wrapper also without resets and with constant ctrl, to split the
#     gap into wrapper cost and workload)
#   2 env eager vs graph-captured, the same env (go1_gaits_flat, go1_gaits at 4096)
#   3 learning phase A/B at 4096 x 24: rsl-rl's optimizer kernels + host KL schedule vs fused + device schedule, and
#     2 mini-batches instead of 4 (half the launches)
#   4 torch.profiler of the replayed env step (go1_gaits, 4096): $OUT/profile_env.txt
#   5 end-to-end training at 4096 / 8192 / 16384 envs (go1_gaits, sim.graph_env_step=required), then 4096 again
#     with runner.check_for_nan=false
# Writes $OUT/bench.jsonl (one JSON line per figure, "figure" names it), $OUT/<stage>.err, $OUT/train_<n>.log,
# $OUT/profile_learn.txt, $OUT/profile_env.txt, $OUT/stages.txt (start, end, rc of each stage) and a summary on stdout;
# at the end all but bench.jsonl and gpu.txt are packed into $OUT/logs.tgz (a call returns only ~8 files: on
# 2026-12-24 the profiles and training logs of 16 loose files stayed on the machine).
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
BUDGET=${1:-480}; T0=$SECONDS
export PYTHONUNBUFFERED=1 MUJOCO_GL=egl
B=legged_gait/scripts/benchmark.py
J="$OUT/bench.jsonl"; touch "$J"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/gpu.txt"

left() { echo $((BUDGET - (SECONDS - T0))); }
# run NAME ESTIMATE_S CAP_S command...: stdout -> $OUT/NAME.out (tagged into bench.jsonl), stderr -> $OUT/NAME.err
run() {
  local name=$1 est=$2 cap=$3; shift 3
  local l; l=$(left)
  if (( l < est )); then echo "skip $name at $((SECONDS - T0)) s ($l s left, needs ~$est)" | tee -a "$OUT/stages.txt"; return; fi
  (( cap > l )) && cap=$l
  echo "start $name at $((SECONDS - T0)) s" >> "$OUT/stages.txt"
  timeout -s INT -k 10 "$cap" "$@" > "$OUT/$name.out" 2>> "$OUT/$name.err"
  local rc=$?
  echo "end $name at $((SECONDS - T0)) s (rc $rc)" >> "$OUT/stages.txt"
  python tools/gpu/jsonl.py "$name" < "$OUT/$name.out" >> "$J" 2>> "$OUT/stages.txt"
}

# 1. physics: bare first (it also compiles mujoco-warp's kernels, cached for the later processes), then the wrapper
run bare 150 240 python .gpu/bare_physics.py resources/robots/go1/go1.xml --nworld 4096 8192
run wrapper 40 90 python $B physics --nworld 4096 8192 --graph on --steps 200 --native_seconds 0.5
run wrapper_no_resets 30 60 python $B physics --nworld 4096 --graph on --steps 200 --native_seconds 0.2 \
  --reset_fraction 0
run wrapper_constant_ctrl 30 60 python $B physics --nworld 4096 --graph on --steps 200 --native_seconds 0.2 \
  --reset_fraction 0 --ctrl_noise 0

# 2. env: the same env eagerly, then graph-captured (a failed capture: "env_step_graph": false, the error in .err)
run env_flat 60 150 python $B env --task go1_gaits_flat --num_envs 4096 --steps 200 --graph_ab
run env_full 60 150 python $B env --task go1_gaits --num_envs 4096 --steps 200 --graph_ab

# 3. learning phase: before (rsl-rl's optimizer kernels, KL compared on the host each mini-batch) / after (defaults)
run learn 80 180 python $B learn --num_envs 4096 --steps_per_env 24 --repeats 5 --top 30 \
  --variant "rsl:algorithm.optimizer_impl=default,algorithm.lr_schedule_on_device=false" --variant fast \
  --variant "mb2:algorithm.num_mini_batches=2"  # half the mini-batch steps: is the phase launch-bound (half the time)?
cp "$OUT/learn.err" "$OUT/profile_learn.txt" 2>/dev/null

# 4. profile of the replayed env step (top ops by CUDA time)
run profile 50 120 python $B profile --task go1_gaits --num_envs 4096 --steps 10 --top 40
cp "$OUT/profile.err" "$OUT/profile_env.txt" 2>/dev/null

# 5. training: a few iterations per size; the env-step graph is required (a failed capture stops the run, with why)
# (last, if time is left: 4096 without rsl-rl's per-step NaN check, ~12 host syncs per env step)
for run in 4096 8192 16384 4096_nonan; do
  n=${run%%_*}; its=8; [[ $n == 16384 ]] && its=6
  extra=(); [[ $run == *_nonan ]] && extra=(runner.check_for_nan=false)
  l=$(left)
  if (( l < 70 )); then echo "skip train_$run ($l s left)" | tee -a "$OUT/stages.txt"; continue; fi
  cap=$(( l < 150 ? l : 150 ))
  echo "start train_$run at $((SECONDS - T0)) s" >> "$OUT/stages.txt"
  timeout -s INT -k 10 "$cap" python legged_gait/scripts/train.py --task go1_gaits --num_envs "$n" \
    --max_iterations "$its" --log_root /tmp/tp_logs --run_name "tp$run" --log_format full \
    --set env.sim.graph_env_step=required "${extra[@]}" > "$OUT/train_$run.log" 2>&1
  echo "end train_$run at $((SECONDS - T0)) s (rc $?)" >> "$OUT/stages.txt"
  python tools/gpu/iteration_times.py "$OUT/train_$run.log" "$n" "$run" >> "$J" 2>> "$OUT/stages.txt"
done
nvidia-smi --query-gpu=memory.used --format=csv,noheader | sed 's/^/memory.used at the end: /' >> "$OUT/gpu.txt"
echo "total $((SECONDS - T0)) s" | tee -a "$OUT/stages.txt"
cat "$OUT/stages.txt"
python tools/gpu/summary.py "$J"
# a call brings back only a few files: everything but the figures and the card travels as one archive
(cd "$OUT" && tar czf logs.tgz --exclude=logs.tgz --exclude=bench.jsonl --exclude=gpu.txt -- * \
  && find . -maxdepth 1 -type f ! -name logs.tgz ! -name bench.jsonl ! -name gpu.txt -delete)
