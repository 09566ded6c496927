#!/usr/bin/env bash
# The Python client example against a real coordinator and worker on loopback: it submits a
# 2-frame manhole sequence (uploading the scene and its per-frame VDBs), watches it to the end,
# and the frames are there. Usage: test_example.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
BUILD=$1
SRC=$2
WORK=$(mktemp -d /tmp/umbra-python-example.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$WORK"' EXIT
"$BUILD/coordinator/umbra-coordinator" --listen 127.0.0.1:0 --port-file "$WORK/port" \
  --data "$WORK/data" --output-root "$WORK/out" 2>"$WORK/coordinator.log" &
for _ in $(seq 200); do [ -s "$WORK/port" ] && break; sleep 0.05; done
TARGET=127.0.0.1:$(cat "$WORK/port")
"$BUILD/worker/umbra-worker" --coordinator "$TARGET" --threads 2 --cache "$WORK/cache" \
  2>"$WORK/worker.log" &
PYTHONPATH="$BUILD/examples/python" /usr/bin/python3 "$SRC/examples/python/submit_and_watch.py" \
  "$SRC/scenes/manhole/scene.json" --coordinator "$TARGET" --frames 4-5 --resolution 64x36 \
  --spp 4 --tile 32 -o py/manhole.####.exr >"$WORK/stdout" 2>"$WORK/stderr" || {
  echo "the example failed:"; cat "$WORK/stderr" "$WORK/coordinator.log"; exit 1; }
grep -q '^job-' "$WORK/stdout" || { echo "no job id on stdout"; cat "$WORK/stdout"; exit 1; }
grep -q 'JOB_DONE tasks 8/8 frames 2/2' "$WORK/stderr" || { echo "no final progress"; cat "$WORK/stderr"; exit 1; }
grep -q '3 assets, 3 uploaded' "$WORK/stderr" || { echo "assets not uploaded as expected"; cat "$WORK/stderr"; exit 1; }
for f in 0004 0005; do
  [ -s "$WORK/out/py/manhole.$f.exr" ] || { echo "frame $f missing"; exit 1; }
done
echo "python client example OK: $(head -1 "$WORK/stdout") wrote frames 4-5"
