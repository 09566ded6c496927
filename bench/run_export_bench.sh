#!/usr/bin/env bash
# The Blender exporter on a 240-frame shot against Blender's own evaluation of the same frames,
# alternated in one Blender process (bench/blender_export_bench.py builds the shot: a static set,
# a character-like deforming mesh, a camera on a path). Prints each round and the medians.
#   bench/run_export_bench.sh [FRAMES] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
FRAMES=${1:-240}
ROUNDS=${2:-5}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
blender -b --factory-startup --python bench/blender_export_bench.py -- "$OUT" "$FRAMES" "$ROUNDS" \
  2>&1 | grep -E '^(round|blender_export_bench)'
