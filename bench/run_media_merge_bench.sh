#!/usr/bin/env bash
# Overlapping media (issue 14): the medium set's lazy k-way merge against the build before it
# (which collected and sorted every segment of every medium up front), side by side in
# interleaved rounds. Scenes: the Cornell plume alone (one medium: must not change), and the
# plume overlapped by two more copies of it and a fog box (four media along most rays).
#   bench/run_media_merge_bench.sh OLD_BUILD NEW_BUILD [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
OLD=$1
NEW=$2
ROUNDS=${3:-5}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
SMOKE=$(pwd)/scenes/cornell-smoke/smoke.vdb
# The plume scene with three overlapping copies (different density scales, so each is its own
# load in either build) and a fog box around them.
python3 - "$SMOKE" "$OUT/overlap.json" <<'PY'
import json, sys
smoke, out = sys.argv[1], sys.argv[2]
doc = json.load(open("scenes/cornell-smoke/scene.json"))
for o in doc["objects"]:
    if o.get("medium", {}).get("type") == "vdb":
        o["medium"]["file"] = smoke
        base = o
for k, (dx, dz, s) in enumerate([(0.35, 0.1, 24), (0.15, 0.4, 20)]):
    m = json.loads(json.dumps(base))
    m["name"] = "smoke%d" % (k + 2)
    m["medium"]["density_scale"] = s
    m["transform"] = base["transform"] + [{"translate": [dx, 0, dz]}]
    doc["objects"].append(m)
doc["objects"].append({"name": "haze", "medium": {"type": "homogeneous", "density": 0.3, "albedo": 0.9},
                       "transform": [{"scale": [0.9, 0.9, 0.9]}, {"translate": [0, 1, 0]}]})
doc.pop("shadow_layers", None)
json.dump(doc, open(out, "w"))
PY
sed "s|\"smoke.vdb\"|\"$SMOKE\"|" scenes/cornell-smoke/scene.json >"$OUT/plume.json"
declare -A t
for ((r = 0; r < ROUNDS; ++r)); do
    for scene in plume overlap; do
        for b in old new; do
            bin=$OLD
            [ $b = new ] && bin=$NEW
            /usr/bin/time -f "%e" -o "$OUT/time" "$bin/cli/umbra" render "$OUT/$scene.json" \
                --spp 32 -q --no-preview -o "$OUT/$scene-$b.exr"
            t[$scene$b]+="$(cat "$OUT/time") "
        done
    done
done
med() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "## Overlapping media: lazy merge vs sorted segments (256x256, 32 spp, 2 threads, median of $ROUNDS)"
echo "| scene | media | before s | after s | after / before |"
echo "|---|---|---|---|---|"
for scene in plume overlap; do
    o=$(med "${t[${scene}old]}")
    n=$(med "${t[${scene}new]}")
    echo "| $scene | $([ $scene = plume ] && echo 1 || echo 4) | $o | $n | $(echo "scale=3; $n / $o" | bc) |"
done
