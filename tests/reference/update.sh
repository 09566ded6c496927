#!/usr/bin/env bash
# Re-renders every reference in tests/reference/references.json into tests/reference/NAME.exr.
# Run after a change that is meant to alter the images, look at the PNGs, and commit both.
# Usage: tests/reference/update.sh [BUILD_DIR]
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
# References say only "nothing changed", never "this is right": they may be replaced only by
# a renderer that passes the tests that do not trust it (identities, furnace, closed forms).
CORRECTNESS="ShadowLayers.*:Kinds/Identity.*:Kinds/IdentityCasterEvents.*:ShadowControls.*:ShadingNormals.*:InvalidSamples.*"
CORRECTNESS+=":Furnace.*:SingleScattering.*:Transmittance.*:PointLight.*"
if ! "$BUILD/tests/umbra_tests" --gtest_filter="$CORRECTNESS" --gtest_brief=1 >/tmp/umbra-update-check.log 2>&1; then
  grep -E '^\[  FAILED  \]' /tmp/umbra-update-check.log | sort -u >&2 || true
  echo "update.sh: refusing to replace the references: the correctness tests above fail" \
       "(log: /tmp/umbra-update-check.log)" >&2
  exit 1
fi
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
