#!/usr/bin/env bash
# One `kagami batch` of six mixed small scenarios against six `kagami render` processes
# of the same frames (issue 24's goal: the batch at most 0.5 of the processes), rounds
# alternating the order so that the machine's drift spreads over both. The batch judges
# against goldens it made in a first, unmeasured run (what a CI run does), with --exr none
# (render writes no EXR either). Prints each round and the medians' ratio.
# Usage: bench/batch_vs_render.sh [ROUNDS] (default 5); KAGAMI=path/to/kagami; SIZE=N for
# N×N frames (default 256).
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-5}
SIZE=${SIZE:-256}
KAGAMI=${KAGAMI:-target/release/kagami}
SAMPLES=${KAGAMI_GLTF_SAMPLES:-../shared/gltf-samples}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
# name | render arguments (the model first)
SCENARIOS=(
  "spheres|spheres --size ${SIZE}x${SIZE}"
  "sphere-simple|sphere --shading simple --size ${SIZE}x${SIZE}"
  "spheres-orbit|spheres --size ${SIZE}x${SIZE} --orbit=-40,70,"
  "duck|$SAMPLES/Duck/glTF/Duck.gltf --size ${SIZE}x${SIZE}"
  "sheen|$SAMPLES/SheenCloth/glTF/SheenCloth.gltf --size ${SIZE}x${SIZE}"
  "texture-settings|$SAMPLES/TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb --size ${SIZE}x${SIZE}"
)
python3 - "$TMP/suite.json" "${SCENARIOS[@]}" <<'EOF'
import json, sys, shlex
out, rows = sys.argv[1], sys.argv[2:]
scen = []
for row in rows:
    name, args = row.split("|", 1)
    a = shlex.split(args)
    w, h = (int(v) for v in a[a.index("--size") + 1].split("x"))
    s = {"name": name, "model": __import__("os").path.abspath(a[0]) if "/" in a[0] else a[0], "dimensions": {"width": w, "height": h}}
    if "--shading" in a: s["shading"] = a[a.index("--shading") + 1]
    for x in a:
        if x.startswith("--orbit="):
            t, p, _ = x.split("=", 1)[1].split(",")
            s["orbit"] = {"theta": float(t), "phi": float(p)}
    scen.append(s)
json.dump({"scenarios": scen}, open(out, "w"), indent=1)
EOF
"$KAGAMI" batch "$TMP/suite.json" --update --goldens "$TMP/goldens" --out "$TMP/b0" --exr none -q >/dev/null 2>&1 || "$KAGAMI" batch "$TMP/suite.json" --update --goldens "$TMP/goldens" --out "$TMP/b0" --exr none >/dev/null
now() { date +%s.%N; }
batch() { local t0; t0=$(now); "$KAGAMI" batch "$TMP/suite.json" --goldens "$TMP/goldens" --out "$TMP/b" --exr none >/dev/null 2>&1; echo "$(now) - $t0" | bc; }
renders() {
  local t0 row; t0=$(now)
  for row in "${SCENARIOS[@]}"; do
    # shellcheck disable=SC2086
    "$KAGAMI" render ${row#*|} --out "$TMP/r.png" -q 2>/dev/null
  done
  echo "$(now) - $t0" | bc
}
B=(); R=()
for i in $(seq 1 "$ROUNDS"); do
  if [ $((i % 2)) -eq 1 ]; then b=$(batch); r=$(renders); else r=$(renders); b=$(batch); fi
  B+=("$b"); R+=("$r")
  printf 'round %d: batch %.3f s, six renders %.3f s, ratio %.3f\n' "$i" "$b" "$r" "$(echo "$b / $r" | bc -l)"
done
python3 - "${B[*]}" "${R[*]}" <<'EOF'
import statistics, sys
b = [float(x) for x in sys.argv[1].split()]
r = [float(x) for x in sys.argv[2].split()]
mb, mr = statistics.median(b), statistics.median(r)
print(f"median: batch {mb:.3f} s, six renders {mr:.3f} s, ratio {mb / mr:.3f} (goal <= 0.5)")
EOF
