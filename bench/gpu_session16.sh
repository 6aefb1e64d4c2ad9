#!/usr/bin/env bash
# Session 16's one device call (after `bash bench/gpu_machine.sh prepare && xz -9 -T2 -f
# .gpu/kagami` here; carry [".gl", ".gpu"]):
#   bash bench/gpu_session16.sh          # the measurements below
#   bash bench/gpu_session16.sh suite    # every test binary under validation, one bench round
# 1. the shadow maps by the rasterizer against compute (--shadow-raster hw|compute),
#    alternated, on the default scene at 1920x1080 on the shared sky (12 layers of 2048²),
#    with shadows and occlusion off for the frame's ratio, on the forward and the compute
#    path, at two map sizes, and on a model with cut-out casters;
# 2. the tests of shadows (the closed forms, by either rasterizer), the frame graph,
#    animation (posed casters) under validation;
# 3. what issue 12 still owed (bench/gpu_issue12.sh core: the paths, 10,000 lights, the
#    4K dump) and the environment precompute (bench/gpu_ibl.sh's).
# Everything goes into $OUT/all.tgz (the device tool brings back a few files only);
# bench.txt and tests.txt are the summaries.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
export KAGAMI=$K DEVICE=gpu
W=/tmp/s16
mkdir -p $W
{
    nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv
    $K devices
} >"$OUT/bench.txt" 2>&1
step() { # step NAME TIMEOUT COMMAND...: output to $W/NAME.txt, its summary lines in bench.txt
    local name=$1 t=$2
    shift 2
    local s rc
    s=$(date +%s%N)
    timeout "$t" "$@" >"$W/$name.txt" 2>&1
    rc=$?
    echo "== $name rc=$rc $((($(date +%s%N) - s) / 1000000)) ms" >>"$OUT/bench.txt"
    grep -E "^shadows:|GPU pass|shadow|occlusion passes|^  (forward|ao prepass|gtao|shade|visibility|gbuffer)|Mrays|error|panick" "$W/$name.txt" >>"$OUT/bench.txt"
}
sky=.gpu/sky.hdr
if [ "${1:-}" = ab ]; then
    # The binaries that failed on the GPU, by either rasterizer (KAGAMI_SHADOW_RASTER),
    # with their assertion messages: `bash bench/gpu_session16.sh ab`.
    for r in hw compute; do
        for t in ${AB_TESTS:-ao compute_path gltf_shading bench golden harness batch probe trace gltf_features}; do
            echo "== $t ($r)"
            KAGAMI_SHADOW_RASTER=$r timeout 200 "/tmp/ktests/$t" --test-threads=8 >"/tmp/kt/$t-$r.log" 2>&1
            echo "rc=$?"
            grep -E "^test result|panicked" -A2 "/tmp/kt/$t-$r.log" | grep -v "^note:" | cut -c1-400 | head -16
        done
    done >"$OUT/tests.txt" 2>&1
    cat "$OUT/tests.txt"
    exit 0
fi
if [ "${1:-}" = suite ]; then
    # Every test binary under validation (the window's needs a display), then one round
    # of the shadow benchmark: `bash bench/gpu_session16.sh suite`.
    for t in /tmp/ktests/*; do gpu_test "$(basename "$t")" 240; done >"$OUT/tests.txt" 2>&1
    B="bench spheres --device gpu --size 1920x1080 --frames 60 --warmup 5 --env $sky --passes"
    for r in hw compute; do step "suite_$r" 60 $K $B --shadow-raster $r; done
    step suite_none 60 $K $B --shadows off --ao off
    tar czf "$OUT/all.tgz" -C /tmp/kt --exclude='*.exr' --exclude='*.png' . 2>/dev/null
    cat "$OUT/bench.txt" "$OUT/tests.txt"
    exit 0
fi
B="bench spheres --device gpu --size 1920x1080 --frames 60 --warmup 5 --env $sky --passes"
for round in 1 2; do
    step "hw_$round" 60 $K $B --shadow-raster hw
    step "compute_$round" 60 $K $B --shadow-raster compute
done
step none 60 $K $B --shadows off --ao off
step ao_only 60 $K $B --shadows off
step hw_1024 60 $K $B --shadow-raster hw --shadow-map-size 1024
step compute_1024 60 $K $B --shadow-raster compute --shadow-map-size 1024
step cpath_compute 60 $K $B --path compute --shadow-raster compute
step cpath_none 60 $K $B --path compute --shadows off --ao off
ab=.gpu/gltf-samples/AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb
step alpha_hw 60 $K bench "$ab" --device gpu --size 1920x1080 --frames 60 --warmup 5 --passes --shadow-raster hw
step alpha_compute 60 $K bench "$ab" --device gpu --size 1920x1080 --frames 60 --warmup 5 --passes --shadow-raster compute
for r in hw compute; do
    $K render spheres --device gpu --size 1280x720 --env $sky --shadow-raster $r --validation --out "$W/spheres_sky_$r.png" >>"$W/frames.txt" 2>&1
    echo "render $r rc=$?" >>"$W/frames.txt"
done
cp "$W/spheres_sky_compute.png" "$OUT/" 2>/dev/null
python3 - "$W/spheres_sky_hw.png" "$W/spheres_sky_compute.png" >>"$OUT/bench.txt" 2>&1 <<'EOF' || true
import sys, zlib, struct
def rgba(path):
    data = open(path, 'rb').read()
    pos, idat, w, h, ct = 8, b'', 0, 0, 0
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b'IHDR':
            w, h, _, ct = struct.unpack('>IIBB', body[:10])
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    raw, bpp = zlib.decompress(idat), 4 if ct == 6 else 3
    stride, out, prev = w * bpp, bytearray(), bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            p = [0, a, b, (a + b) // 2, 0][f]
            if f == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            line[i] = (line[i] + p) & 255
        out += line
        prev = line
    return out, bpp
(a, bpp), (b, _) = rgba(sys.argv[1]), rgba(sys.argv[2])
d = [max(abs(a[i + c] - b[i + c]) for c in range(3)) for i in range(0, len(a), bpp)]
print(f"hw vs compute frame (1280x720, sky): max {max(d)}/255, {sum(x > 2 for x in d)} of {len(d)} pixels over 2/255")
EOF
for t in shadows frame_graph animation; do gpu_test "$t" 150; done >"$OUT/tests.txt" 2>&1
# Issue 12's core measurements (bench/gpu_issue12.sh core, without its tests).
step paths 120 bash bench/gpu_output.sh paths
step lights 60 bash -c "for n in 1000 10000; do $K bench spheres --device gpu --size 1920x1080 --point-lights \$n --clusters on --frames 30 --readback rgba8 --json; done"
step dump 60 bash bench/gpu_output.sh dump
step precompute 60 bash -c "$K bench --device gpu --env $sky --ibl-size 256 --ibl-levels 5 --ibl-samples 1024 --precompute 20; $K bench --device gpu --env studio --precompute 20"
cp -r /tmp/kt $W/kt 2>/dev/null
tar czf "$OUT/all.tgz" -C $W --exclude='*.exr' . 2>/dev/null
cat "$OUT/bench.txt" "$OUT/tests.txt"
