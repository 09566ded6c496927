#!/usr/bin/env bash
# Re-renders every reference in tests/reference/references.json into tests/reference/NAME.exr.
# Run after a change that is meant to alter the images, look at the PNGs, and commit both.
# Usage: tests/reference/update.sh [BUILD_DIR]
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
python3 - "$ROOT" "$BUILD" <<'PY'
import json, shlex, subprocess, sys
root, build = sys.argv[1], sys.argv[2]
refs = json.load(open(f"{root}/tests/reference/references.json"))["references"]
for r in refs:
    out = f"{root}/tests/reference/{r['name']}.exr"
    cmd = [f"{build}/cli/umbra", "render", f"{root}/{r['scene']}", *shlex.split(r["args"]),
           "--threads", "2", "-o", out, "-q"]
    print(" ".join(cmd))
    subprocess.run(cmd, check=True)
PY
