#!/usr/bin/env bash
# Side-by-side shadow-layer benchmarks (issue 3), interleaved rounds so machine noise hits every
# configuration alike; reports the minimum and median render time of each.
#   bench/run_layer_bench.sh [BUILD_DIR] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
ROUNDS=${2:-5}
BENCH="$BUILD/bench/umbra_bench"

run_series() {  # title scene spp resolution config...
    local title=$1 scene=$2 spp=$3 res=$4
    shift 4
    local configs=("$@")
    declare -A times zrp
    for ((r = 0; r < ROUNDS; ++r)); do
        for c in "${configs[@]}"; do
            local out
            out=$("$BENCH" --scene "$scene" --spp "$spp" --resolution "$res" --casters "$c")
            times[k$c]+="$(awk '/render time/ {print $3}' <<<"$out") "
            zrp[k$c]=$(awk '/zero-radiance/ {print $2}' <<<"$out")
        done
    done
    echo "## $title ($spp spp, ${res}x${res}, 1 thread, $ROUNDS rounds)"
    echo "| N | casters | min s | median s | zero-radiance % |"
    echo "|---|---|---|---|---|"
    for c in "${configs[@]}"; do
        local n=0
        [ -n "$c" ] && n=$(tr ',' '\n' <<<"$c" | wc -l)
        local sorted
        sorted=$(tr ' ' '\n' <<<"${times[k$c]}" | grep . | sort -g)
        local min med
        min=$(head -1 <<<"$sorted")
        med=$(sed -n "$(((ROUNDS + 1) / 2))p" <<<"$sorted")
        echo "| $n | ${c:-none} | $min | $med | ${zrp[k$c]} |"
    done
    echo
}

run_series "cornell-smoke" scenes/cornell-smoke/scene.json 64 128 "" smoke smoke,tall_box,short_box
chess=("")
acc=""
for i in 0 1 2 3 4 5 6 7 8 9; do
    acc="$acc${acc:+,}piece$i"
    chess+=("$acc")
done
run_series "chess" scenes/chess/scene.json 64 96 "${chess[@]}"
