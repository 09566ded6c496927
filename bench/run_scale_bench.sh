#!/usr/bin/env bash
# Production-scale output (issue 14): chess with N = 0 and N = 10 casters (1023 layers) at
# 1920x1080, 4 spp, the whole `umbra render` command (load, render, resolve, write) side by side
# in interleaved rounds; then the N = 10 frame through a loopback farm of two workers, with the
# coordinator's peak RSS. Prints a Markdown table for bench/RESULTS.md.
#   bench/run_scale_bench.sh [BUILD_DIR] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
ROUNDS=${2:-3}
UMBRA="$BUILD/cli/umbra"
SCENE=scenes/chess/scene.json
OUT=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$OUT"' EXIT
declare -A wall rss
for ((r = 0; r < ROUNDS; ++r)); do
    for n in 0 10; do
        casters=()
        [ "$n" = 0 ] && casters=(--casters "")
        /usr/bin/time -f "%e %M" -o "$OUT/time" "$UMBRA" render "$SCENE" --resolution 1920x1080 \
            --spp 4 "${casters[@]}" -q --no-preview -o "$OUT/n$n.exr"
        read -r w m <"$OUT/time"
        wall[$n]+="$w "
        rss[$n]+="$m "
    done
done
min() { tr ' ' '\n' <<<"$1" | grep . | sort -g | head -1; }
max() { tr ' ' '\n' <<<"$1" | grep . | sort -g | tail -1; }
w0=$(min "${wall[0]}")
w10=$(min "${wall[10]}")
layers=$("$UMBRA" render "$SCENE" --resolution 1920x1080 --spp 4 --no-preview -o "$OUT/n10.exr" 2>&1 |
    sed -n 's/^umbra: \(.*non-zero layer pixels.*\)$/\1/p')
echo "## chess, 1920x1080, 4 spp, 2 threads: the whole command (min of $ROUNDS rounds)"
echo "| N | layers | wall s | vs N = 0 | peak RSS MB | EXR MB |"
echo "|---|---|---|---|---|---|"
for n in 0 10; do
    w=$(min "${wall[$n]}")
    echo "| $n | $([ $n = 0 ] && echo 0 || echo 1023) | $w | $(echo "scale=2; $w / $w0" | bc) | \
$(($(max "${rss[$n]}") / 1024)) | $(($(stat -c %s "$OUT/n$n.exr") / 1000000)) |"
done
echo
echo "N = 10: $layers"
# The farm: a coordinator and two one-thread workers on loopback.
"$BUILD/coordinator/umbra-coordinator" --listen 127.0.0.1:0 --port-file "$OUT/port" \
    --data "$OUT/data" --output-root "$OUT/farm" --validator "$BUILD/coordinator/umbra-validate" \
    >"$OUT/c.log" 2>&1 &
coordinator=$!
for _ in $(seq 50); do [ -s "$OUT/port" ] && break; sleep 0.1; done
target=127.0.0.1:$(cat "$OUT/port")
for w in 1 2; do
    "$BUILD/worker/umbra-worker" --coordinator "$target" --threads 1 --cache "$OUT/cache$w" \
        --name "w$w" >"$OUT/w$w.log" 2>&1 &
done
start=$(date +%s.%N)
"$UMBRA" submit "$SCENE" --coordinator "$target" --resolution 1920x1080 --spp 4 -o chess.exr \
    --wait -q >/dev/null
end=$(date +%s.%N)
echo
echo "Farm (2 one-thread workers): $(echo "$end - $start" | bc) s wall, coordinator peak RSS \
$(($(awk '/VmHWM/ {print $2}' /proc/$coordinator/status) / 1024)) MB, EXR \
$(($(stat -c %s "$OUT/farm/chess.exr") / 1000000)) MB"
