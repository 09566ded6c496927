#!/usr/bin/env bash
# Runs each libFuzzer target for SECONDS from its committed seed corpus (tests/fuzz/corpus/*).
# New inputs go to a scratch corpus, crashes to BUILD/fuzz-artifacts/; any finding fails.
# Usage: tests/fuzz/run.sh [BUILD_DIR] [SECONDS]
set -euo pipefail
BUILD=${1:-build-fuzz}
SECONDS_EACH=${2:-60}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
ARTIFACTS=$BUILD/fuzz-artifacts
mkdir -p "$ARTIFACTS"
status=0
# A damaged length can make OpenVDB or OpenEXR ask for any amount of memory; that must end in
# std::bad_alloc (as under the validator's limit), not in ASan's report of a huge allocation.
export ASAN_OPTIONS=${ASAN_OPTIONS:-allocator_may_return_null=1}
# target:corpus:max_len (an OpenVDB file holds its internal nodes' masks: ~75 KB at least).
# fuzz_vdb_loader is not in the default list: on damaged files OpenVDB 10 itself allocates from
# garbage lengths (gigabytes from a few KB) and leaks the nodes it read when it throws — the
# library's behaviour, which the farm contains by reading assets only in limit-bound processes
# (umbra-validate, umbra-worker --max-memory). Run it with FUZZ_TARGETS=all (docs/reliability.md).
TARGETS="fuzz_scene_parser:scene:65536 fuzz_tile_decoder:tile:65536 fuzz_ply_reader:ply:65536
         fuzz_obj_loader:obj:65536 fuzz_exr_environment:exr:65536 fuzz_texture:texture:65536
         fuzz_instances_curves:numbers:16384"
if [ "${FUZZ_TARGETS:-}" = all ]; then TARGETS="$TARGETS fuzz_vdb_loader:vdb:131072"; fi
for entry in $TARGETS; do
  IFS=: read -r target corpus max_len <<<"$entry"
  extra=""
  [ "$target" = fuzz_vdb_loader ] && extra="-detect_leaks=0" # OpenVDB's own leaks on a throw
  # OpenImageIO keeps a few bytes per damaged file it has seen (a string its readers set and
  # never free: 31-62 bytes, inside the uninstrumented library) — not Umbra's memory.
  asan=$ASAN_OPTIONS
  if [ "$target" = fuzz_texture ]; then extra="-detect_leaks=0"; asan="$asan:detect_leaks=0"; fi
  scratch=$(mktemp -d "/tmp/umbra-$corpus-corpus.XXXXXX")
  echo "== $target: ${SECONDS_EACH}s from $(ls "$ROOT/tests/fuzz/corpus/$corpus" | wc -l) seeds"
  if ! ASAN_OPTIONS=$asan "$BUILD/tests/fuzz/$target" -max_total_time="$SECONDS_EACH" -timeout=10 \
      -rss_limit_mb=4096 -malloc_limit_mb=65536 -max_len="$max_len" $extra -print_final_stats=1 \
      -artifact_prefix="$ARTIFACTS/$target-" "$scratch" "$ROOT/tests/fuzz/corpus/$corpus" \
      2>"$BUILD/$target.log"; then
    echo "$target: FINDING (see $BUILD/$target.log and $ARTIFACTS)"
    tail -40 "$BUILD/$target.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$BUILD/$target.log" || true
    echo "$target: no findings"
  fi
  rm -rf "$scratch"
done
exit $status
