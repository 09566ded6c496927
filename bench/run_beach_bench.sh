#!/usr/bin/env bash
# Production scale in geometry and volume: the BEACH-like scene (scenes/beach/README.md: 67 M
# instanced triangles, 1 M grass curves, three placements of a 168 M-voxel cloud) at 1920x1080
# and a few spp, with N = 0 (`--casters ""`) and N = 3 (the clouds, 7 layers) in interleaved
# rounds: the whole command's wall time and peak RSS, the load time (start to the CLI's
# "rendering" line: process start, scene load, BVH and majorant builds) and the render time
# (the CLI's "done in"). Then the N = 3 frame through a loopback farm of two one-thread workers,
# with the coordinator's and the workers' peak RSS. Prints a Markdown table for bench/RESULTS.md.
#   bench/run_beach_bench.sh [BUILD_DIR] [ROUNDS] [SPP] [SCENE] [RESOLUTION]
# e.g. a quick check of the script itself on the small beach:
#   bench/run_beach_bench.sh build 1 4 scenes/beach/small/scene.json 320x180
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
ROUNDS=${2:-3}
SPP=${3:-4}
SCENE=${4:-scenes/beach/scene.json}
RES=${5:-1920x1080}
UMBRA="$BUILD/cli/umbra"
if [ ! -f "$SCENE" ]; then
    echo "run_beach_bench: $SCENE is missing; generate it as scenes/beach/README.md says" >&2
    exit 2
fi
OUT=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$OUT"' EXIT

# One render: wall and peak RSS from /usr/bin/time, the load time from when the CLI's stderr
# says it starts rendering (each line stamped as it arrives), the render time from "done in".
render() { # N EXTRA_ARGS...
    local n=$1
    shift
    local start
    start=$EPOCHREALTIME
    /usr/bin/time -f "%e %M" -o "$OUT/time" "$UMBRA" render "$SCENE" --resolution "$RES" \
        --spp "$SPP" --no-preview -o "$OUT/n$n.exr" "$@" 2>&1 >/dev/null |
        while IFS= read -r line; do printf '%s %s\n' "$EPOCHREALTIME" "$line"; done >"$OUT/log$n"
    read -r w m <"$OUT/time"
    wall[$n]+="$w "
    rss[$n]+="$m "
    load[$n]+="$(awk -v s="$start" '$2 == "umbra:" && $3 == "rendering" {printf "%.2f", $1 - s; exit}' \
        "$OUT/log$n") "
    took[$n]+="$(sed -n 's/.* umbra: done in \([0-9.]*\)s.*/\1/p' "$OUT/log$n") "
}
declare -A wall rss load took
for ((r = 0; r < ROUNDS; ++r)); do
    render 0 --casters ""
    render 3
done
min() { tr ' ' '\n' <<<"$1" | grep . | sort -g | head -1; }
max() { tr ' ' '\n' <<<"$1" | grep . | sort -g | tail -1; }
w0=$(min "${wall[0]}")
layers=$(sed -n 's/^[0-9.]* umbra: \(.*non-zero layer pixels.*\)$/\1/p' "$OUT/log3")
echo "## beach ($SCENE), $RES, $SPP spp, $(nproc) threads: the whole command (min of $ROUNDS rounds)"
echo "| N | layers | wall s | vs N = 0 | load s | render s | peak RSS MB | EXR MB |"
echo "|---|---|---|---|---|---|---|---|"
mb() { awk -v b="$(stat -c %s "$1")" 'BEGIN {printf "%.1f", b / 1e6}'; }
for n in 0 3; do
    w=$(min "${wall[$n]}")
    echo "| $n | $([ $n = 0 ] && echo 0 || echo 7) | $w | \
$(awk -v a="$w" -v b="$w0" 'BEGIN {printf "%.2f", a / b}') | $(min "${load[$n]}") | \
$(min "${took[$n]}") | $(($(max "${rss[$n]}") / 1024)) | $(mb "$OUT/n$n.exr") |"
done
echo
echo "N = 3: $layers"

# The farm: a coordinator and two one-thread workers on loopback. The submission check loads
# the scene in a child process under an address-space limit; the cloud alone needs more than
# the default 2 GB, so the limit is raised.
"$BUILD/coordinator/umbra-coordinator" --listen 127.0.0.1:0 --port-file "$OUT/port" \
    --data "$OUT/data" --output-root "$OUT/farm" --validator "$BUILD/coordinator/umbra-validate" \
    --validate-max-memory-mb 16384 >"$OUT/c.log" 2>&1 &
coordinator=$!
for _ in $(seq 50); do [ -s "$OUT/port" ] && break; sleep 0.1; done
target=127.0.0.1:$(cat "$OUT/port")
workers=()
for w in 1 2; do
    "$BUILD/worker/umbra-worker" --coordinator "$target" --threads 1 --cache "$OUT/cache$w" \
        --name "w$w" >"$OUT/w$w.log" 2>&1 &
    workers+=($!)
done
start=$EPOCHREALTIME
"$UMBRA" submit "$SCENE" --coordinator "$target" --resolution "$RES" --spp "$SPP" -o beach.exr \
    --wait -q >/dev/null 2>"$OUT/submit.log"
end=$EPOCHREALTIME
hwm() { echo $(($(awk '/VmHWM/ {print $2}' "/proc/$1/status") / 1024)); }
echo
echo "Farm (2 one-thread workers, N = 3): \
$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.1f", b - a}') s wall (upload included), \
coordinator peak RSS $(hwm $coordinator) MB, workers $(hwm "${workers[0]}") and \
$(hwm "${workers[1]}") MB, EXR $(mb "$OUT/farm/beach.exr") MB"
