#!/usr/bin/env bash
# Noise at equal time (issue 15), each scene's variants rendered side by side in one run
# (umbra_bench_noise interleaves the seeds): light selection, area-light and medium light
# sampling against the strategy before them ("old": uniform selection, sampling by area,
# distance sampling alone in media), and the main image with layers, under each
# shadow_layers.caster_events, against the same render without casters.
# Usage: bench/run_noise_bench.sh [BUILD_DIR] [SEEDS]
set -euo pipefail
BUILD=${1:-build}
SEEDS=${2:-8}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B="$BUILD/bench/umbra_bench_noise"
OLD='{"render":{"light_selection":"uniform","area_light_sampling":"area","medium_light_sampling":"distance"}}'
DIST='{"render":{"medium_light_sampling":"distance"}}'
SA='{"render":{"area_light_sampling":"solid_angle"}}'
echo "# $(date -u +%F) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
"$B" --scene "$ROOT/bench/scenes/cornell-fog.json" --seeds "$SEEDS" --spp 16 \
  --variant "default={}" --variant "old=$OLD" --variant "distance=$DIST" --variant "solid angle=$SA"
# The same away from the lamp (rows 16 and below): the halo and the walls, without the lamp's
# own pixels.
"$B" --scene "$ROOT/bench/scenes/cornell-fog.json" --seeds "$SEEDS" --spp 16 --region 0,16,128,128 \
  --variant "default={}" --variant "old=$OLD" --variant "distance=$DIST"
"$B" --scene "$ROOT/bench/scenes/many-lights.json" --seeds "$SEEDS" --spp 16 \
  --variant "default (tree)={}" --variant "old=$OLD" \
  --variant 'power={"render":{"light_selection":"power"}}'
# The main image with layers: the same render without casters, then shadow_layers.caster_events
# auto (the default), light_first, split, and choose (the paper's strategy, before issue 15).
NONE='no casters={"shadow_layers":{"casters":[]}}'
ev() { echo "$1={\"shadow_layers\":{\"caster_events\":\"$1\"}}"; }
EVENTS=(--variant "$NONE" --variant "$(ev auto)" --variant "$(ev light_first)" --variant "$(ev split)" --variant "$(ev choose)")
"$B" --scene "$ROOT/scenes/cornell-smoke/scene-n3.json" --seeds "$SEEDS" --spp 16 --resolution 128 "${EVENTS[@]}"
"$B" --scene "$ROOT/scenes/cornell-smoke/scene.json" --seeds "$SEEDS" --spp 16 --resolution 128 "${EVENTS[@]}"
# A dense plume (density scale 150) seen directly, no catchers; variance inside the plume.
"$B" --scene "$ROOT/bench/scenes/cornell-smoke-dense.json" --seeds "$SEEDS" --spp 16 \
  --region 54,35,76,90 "${EVENTS[@]}"
# A dense plume under sun and sky (density scale 300, albedo 0.9), variance inside the plume:
# the default against the strategies before it ("before": one light chosen by power, the classic
# Russian roulette, no minorants, every majorant cell walked, density read from the tree), and
# each of those changes undone alone.
BEFORE='{"render":{"light_selection":"power","rr_threshold":1,"control_extinction":"none"},"bench":{"skip_empty_space":false,"dense_density":false}}'
"$B" --scene "$ROOT/bench/scenes/plume-sun-sky.json" --seeds "$SEEDS" --spp 16 \
  --region 54,40,74,100 --variant "default={}" --variant "before=$BEFORE" \
  --variant 'power={"render":{"light_selection":"power"}}' \
  --variant 'classic roulette={"render":{"rr_threshold":1}}' \
  --variant 'no minorants={"render":{"control_extinction":"none"}}' \
  --variant 'walk every cell={"bench":{"skip_empty_space":false}}' \
  --variant 'tree lookups={"bench":{"dense_density":false}}'
