#!/usr/bin/env bash
# Farm overhead benchmark (issue 4): one manhole sequence rendered
#   (a) locally (umbra render, 2 threads),
#   (b) on the farm by 1 worker x 2 threads,
#   (c) on the farm by 2 workers x 1 thread,
# side by side in one run. Reports wall times, the coordinator's time per task (RPC handlers +
# merge, from its /metrics, wall and CPU) and the CPU the farm adds relative to the render CPU
# (tile seconds x threads per worker).
# Usage: bench/run_farm_bench.sh [BUILD_DIR] [FRAMES] [SPP]
set -euo pipefail
BUILD=${1:-build}
FRAMES=${2:-1-4}
SPP=${3:-48}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SCENE=$ROOT/scenes/manhole/scene.json
WORK=$(mktemp -d /tmp/umbra-farm-bench.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; wait 2>/dev/null || true' EXIT
now() { date +%s.%N; }
metric() { curl -s "http://127.0.0.1:$HTTP/metrics" | awk -v m="$1" '$1 == m {print $2}'; }
rpc() { curl -s "http://127.0.0.1:$HTTP/metrics" | awk -v m="$1" -v r="$2" \
  'index($1, m "{rpc=\"" r "\"}") == 1 {print $2}'; }
per_task_rpc() { # $1: umbra_rpc_seconds_total or umbra_rpc_cpu_seconds_total; lease + heartbeat + complete + fail
  echo "$(rpc "$1" lease) + $(rpc "$1" heartbeat) + $(rpc "$1" complete) + $(rpc "$1" fail)" | bc -l; }
cpu_phase() { curl -s "http://127.0.0.1:$HTTP/metrics" | grep "^umbra_merge_phase_cpu_seconds_total{phase=\"$1\"" | awk '{print $2}'; }
phase() { curl -s "http://127.0.0.1:$HTTP/metrics" | grep "^umbra_merge_phase_seconds_total{phase=\"$1\"" | awk '{print $2}'; }

echo "machine: $(nproc) cores, $(uname -m), $(date -u +%F)"
echo "scene: manhole frames $FRAMES, 320x180, $SPP spp, 64px tiles"

t0=$(now)
"$BUILD/cli/umbra" render "$SCENE" --frames "$FRAMES" --spp "$SPP" --tile 64 --threads 2 \
  -o "$WORK/local.####.exr" -q --no-preview
t1=$(now)
LOCAL=$(echo "$t1 - $t0" | bc -l)
printf "local (2 threads):      %6.2f s\n" "$LOCAL"

run_farm() { # $1 label, $2 workers, $3 threads each
  local dir=$WORK/$2x$3
  mkdir -p "$dir"
  HTTP=$((20000 + RANDOM % 20000))
  "$BUILD/coordinator/umbra-coordinator" --listen 127.0.0.1:0 --port-file "$dir/port" \
    --data "$dir/data" --output-root "$dir/out" --http 127.0.0.1:$HTTP 2>"$dir/coord.log" &
  local cpid=$!
  for _ in $(seq 100); do [ -s "$dir/port" ] && break; sleep 0.05; done
  local target=127.0.0.1:$(cat "$dir/port")
  local pids=()
  for i in $(seq "$2"); do
    "$BUILD/worker/umbra-worker" --coordinator "$target" --threads "$3" --cache "$dir/c$i" \
      2>"$dir/w$i.log" &
    pids+=($!)
  done
  sleep 0.5 # workers register and poll; not part of the job's time
  local s0 s1
  s0=$(now)
  "$BUILD/cli/umbra" submit "$SCENE" --coordinator "$target" --frames "$FRAMES" --spp "$SPP" \
    --tile 64 -o "f.####.exr" --wait -q >/dev/null
  s1=$(now)
  local wall rpc merge render tiles bytes
  wall=$(echo "$s1 - $s0" | bc -l)
  rpc=$(per_task_rpc umbra_rpc_seconds_total)
  merge=$(metric umbra_merge_seconds_total)
  render=$(metric umbra_tile_render_seconds_total)
  tiles=$(metric umbra_tiles_merged_total)
  bytes=$(metric umbra_merge_bytes_total)
  printf "%-23s %6.2f s  (%.2fx local)  coordinator %.2f ms/task (rpc %.3f s + merge %.3f s) = %.2f%% of %.2f s render over %d tasks\n" \
    "$1:" "$wall" "$(echo "$wall / $LOCAL" | bc -l)" \
    "$(echo "($rpc + $merge) * 1000 / $tiles" | bc -l)" "$rpc" "$merge" \
    "$(echo "100 * ($rpc + $merge) / $render" | bc -l)" "$render" "$tiles"
  local scene tilet exr
  scene=$(phase scene); tilet=$(phase tiles); exr=$(phase exr)
  printf "%-23s merge: scene %.3f s, tiles %.3f s, EXR write %.3f s; farm-only overhead (rpc + merge scene + tiles) = %.2f%% of render\n" "" \
    "$scene" "$tilet" "$exr" "$(echo "100 * ($rpc + $scene + $tilet) / $render" | bc -l)"
  printf "%-23s submission (validation, once per job) %.3f s; per-task RPCs %.2f ms/task\n" "" \
    "$(rpc umbra_rpc_seconds_total submit)" "$(echo "$rpc * 1000 / $tiles" | bc -l)"
  printf "%-23s CPU per call: lease %.3f ms (%d calls), heartbeat %.3f ms (%d calls), complete %.3f ms (%d calls)\n" "" \
    "$(echo "1000 * $(rpc umbra_rpc_cpu_seconds_total lease) / $(rpc umbra_rpc_calls_total lease)" | bc -l)" \
    "$(rpc umbra_rpc_calls_total lease)" \
    "$(echo "1000 * $(rpc umbra_rpc_cpu_seconds_total heartbeat) / ($(rpc umbra_rpc_calls_total heartbeat) + 0.000001)" | bc -l)" \
    "$(rpc umbra_rpc_calls_total heartbeat)" \
    "$(echo "1000 * $(rpc umbra_rpc_cpu_seconds_total complete) / $(rpc umbra_rpc_calls_total complete)" | bc -l)" \
    "$(rpc umbra_rpc_calls_total complete)"
  printf "%-23s CPU merge: scene %.3f s, tiles %.3f s\n" "" "$(cpu_phase scene)" "$(cpu_phase tiles)"
  local cpu
  cpu=$(echo "$(per_task_rpc umbra_rpc_cpu_seconds_total) + $(cpu_phase scene) + $(cpu_phase tiles)" | bc -l)
  printf "%-23s CPU the farm adds (per-task RPC handlers + merge scene + tiles): %.3f s = %.2f%% of render CPU (%.2f ms/task)\n" "" \
    "$cpu" "$(echo "100 * $cpu / ($render * $3)" | bc -l)" "$(echo "1000 * $cpu / $tiles" | bc -l)"
  printf "%-23s merge throughput %.0f MB/s of spooled tiles (%.1f MB)\n" "" \
    "$(echo "$bytes / 1000000 / $tilet" | bc -l)" "$(echo "$bytes / 1000000" | bc -l)"
  kill "${pids[@]}" "$cpid"
  wait "${pids[@]}" "$cpid" 2>/dev/null || true
}
run_farm "farm 1 worker x 2 thr" 1 2
run_farm "farm 2 workers x 1 thr" 2 1
rm -rf "$WORK"
