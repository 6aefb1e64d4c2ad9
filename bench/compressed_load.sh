#!/usr/bin/env bash
# Load time of compressed glTF files against their plain sources (issue 23's benchmark):
# the `load:` phase of `kagami render --stats` (the file read, its buffers decoded —
# Draco, meshopt, KTX2/Basis transcoding —, the meshes built, the textures decoded),
# median of RUNS runs per file, the files alternated round by round so that a noisy
# machine shifts them alike. Textures decode through the texture cache unless
# --texture-cache none is given, so a PNG source is decoded every run, as a KTX2 one is
# transcoded every run.
#   bench/compressed_load.sh            (env: RUNS=11 KAGAMI=path SAMPLES=dir)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-11}
KAGAMI=${KAGAMI:-target/release/kagami}
SAMPLES=${SAMPLES:-../shared/gltf-samples}
TMP=$(mktemp -d -t kagami-compressed-load.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
# The Duck with its one texture as KTX2 (tests/data/ktx2: UASTC and ETC1S, made by the
# Basis Universal encoder from the Duck's own PNG).
for k in uastc etc1s; do
    cp "$SAMPLES/Duck/glTF/Duck0.bin" "$TMP/"
    cp "tests/data/ktx2/duck_$k.ktx2" "$TMP/"
    python3 - "$SAMPLES/Duck/glTF/Duck.gltf" "$TMP/duck_$k.gltf" "duck_$k.ktx2" <<'EOF'
import json, sys
doc = json.load(open(sys.argv[1]))
doc["images"] = [{"uri": sys.argv[3], "mimeType": "image/ktx2"}]
for t in doc["textures"]:
    t["extensions"] = {"KHR_texture_basisu": {"source": 0}}
    t.pop("source", None)
doc.setdefault("extensionsUsed", []).append("KHR_texture_basisu")
doc.setdefault("extensionsRequired", []).append("KHR_texture_basisu")
json.dump(doc, open(sys.argv[2], "w"))
EOF
done
files=(
    "Duck plain|$SAMPLES/Duck/glTF/Duck.gltf"
    "Duck Draco|$SAMPLES/Duck/glTF-Draco/Duck.gltf"
    "Duck quantized|$SAMPLES/Duck/glTF-Quantized/Duck.gltf"
    "Duck KTX2 UASTC|$TMP/duck_uastc.gltf"
    "Duck KTX2 ETC1S|$TMP/duck_etc1s.gltf"
    "RiggedSimple plain|$SAMPLES/RiggedSimple/glTF-Binary/RiggedSimple.glb"
    "RiggedSimple Draco|$SAMPLES/RiggedSimple/glTF-Draco/RiggedSimple.gltf"
    "AnimatedMorphCube plain|$SAMPLES/AnimatedMorphCube/glTF-Binary/AnimatedMorphCube.glb"
    "AnimatedMorphCube quantized|$SAMPLES/AnimatedMorphCube/glTF-Quantized/AnimatedMorphCube.gltf"
)
for ((r = 0; r < RUNS; r++)); do
    for entry in "${files[@]}"; do
        name=${entry%%|*}
        file=${entry#*|}
        ms=$("$KAGAMI" render "$file" --size 16x16 --stats --texture-cache none --out "$TMP/x.png" 2>/dev/null | awk '$1 == "load:" {print $2}')
        echo "$name|$ms" >>"$TMP/times"
    done
done
echo "device: $("$KAGAMI" devices 2>/dev/null | head -1); $(nproc) cores; load average $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-30s %10s %10s %10s\n' "file" "median ms" "min" "max"
for entry in "${files[@]}"; do
    name=${entry%%|*}
    grep "^$name|" "$TMP/times" | cut -d'|' -f2 | sort -n | awk -v n="$name" '{v[NR]=$1} END {printf "%-30s %10.2f %10.2f %10.2f\n", n, (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2), v[1], v[NR]}'
done
