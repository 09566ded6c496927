#!/usr/bin/env bash
# The cost of motion blur (issue 16): the manhole scene (N = 1, the smoke as caster), frame 12,
# rendered as shipped (180-degree shutter, moving camera, velocity-blurred smoke), with the
# shutter but without the velocity grid, and as an instant (no shutter), side by side in
# interleaved rounds. The render time is the CLI's own "done in" (loading excluded); the table
# gives the median of the rounds. Prints Markdown for bench/RESULTS.md.
#   bench/run_motion_blur_bench.sh [BUILD_DIR] [ROUNDS] [RESOLUTION] [SPP]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
ROUNDS=${2:-5}
RES=${3:-640x360}
SPP=${4:-32}
UMBRA="$BUILD/cli/umbra"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
src = os.path.abspath("scenes/manhole/scene.json")
doc = json.load(open(src))
smoke = doc["objects"][-1]["medium"]
smoke["file"] = os.path.join(os.path.dirname(src), smoke["file"])
json.dump(doc, open(f"{out}/blurred.json", "w"))
del smoke["velocity_grid"]
json.dump(doc, open(f"{out}/camera_only.json", "w"))
del doc["render"]["shutter"]
json.dump(doc, open(f"{out}/instant.json", "w"))
PY
declare -A took
variants="instant camera_only blurred"
for ((r = 0; r < ROUNDS; ++r)); do
    for v in $variants; do
        t=$("$UMBRA" render "$OUT/$v.json" --frames 12 --resolution "$RES" --spp "$SPP" \
            --no-preview -o "$OUT/$v.exr" 2>&1 | sed -n 's/^umbra: done in \([0-9.]*\)s.*/\1/p')
        took[$v]+="$t "
    done
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
base=$(median "${took[instant]}")
echo "## manhole frame 12, $RES, $SPP spp, N = 1, 2 threads (median of $ROUNDS interleaved rounds)"
echo "| variant | render s | vs instant |"
echo "|---|---|---|"
for v in $variants; do
    m=$(median "${took[$v]}")
    echo "| $v | $m | $(echo "scale=3; $m / $base" | bc) |"
done
