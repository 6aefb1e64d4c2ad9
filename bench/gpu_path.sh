#!/usr/bin/env bash
# The path tracer (issue 20) on the lent NVIDIA machine, one device call, after
# `bench/gpu_machine.sh prepare` here (then `xz -9 .gpu/kagami` to fit the transfer):
#   bash bench/gpu_path.sh     # in a device `run` with carry [".gl", ".gpu"]
# Writes $OUT/bench.txt (Mrays/s at 1080p, 1 spp per pass, 12 bounces, spheres and a
# textured glTF model; wall time of 256² at 64 spp), $OUT/tests.txt (the path tracer's and
# its neighbours' tests under validation) and small EXRs for comparing devices.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
mkdir -p "$OUT/path"
{
    nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv
    $K devices
} >"$OUT/bench.txt" 2>&1
step() { # step NAME TIMEOUT COMMAND...: output to $OUT/path/NAME.txt, a line in bench.txt
    local name=$1 t=$2
    shift 2
    local s rc
    s=$(date +%s%N)
    timeout "$t" "$@" >"$OUT/path/$name.txt" 2>&1
    rc=$?
    echo "$name rc=$rc $((($(date +%s%N) - s) / 1000000)) ms" >>"$OUT/bench.txt"
    grep -E "^(trace|bvh|noise|total|pass GPU|rays|wall):" "$OUT/path/$name.txt" >>"$OUT/bench.txt"
}
duck=.gpu/gltf-samples/Duck/glTF-Binary/Duck.glb
[ -f "$duck" ] || duck=$(ls .gpu/gltf-samples/Duck/glTF*/Duck.gl* | head -1)
tt=.gpu/gltf-samples/TransmissionTest/glTF-Binary/TransmissionTest.glb
# Mrays/s: 1080p, 1 spp per pass (the integrator's dispatch), 12 bounces; the median
# pass of 30 after 3 warm-up, from `bench --integrator path` (timestamps per pass).
step spheres_1080p 120 $K bench spheres --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step duck_1080p 120 $K bench "$duck" --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step transmission_1080p 120 $K bench "$tt" --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step spheres_sky_1080p 120 $K bench spheres --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3 --env .gpu/sky.hdr
step spheres_1080p_render 120 $K render spheres --device gpu --integrator path --size 1920x1080 --spp 32 --stats --out /tmp/kt/s1080.png
# The lavapipe goal's frame on the GPU: 256², 64 spp.
step spheres_256 60 $K render spheres --device gpu --integrator path --size 256x256 --spp 64 --stats --out /tmp/kt/s256.png
step transmission_256 60 $K render "$tt" --device gpu --integrator path --size 256x256 --spp 64 --stats --out /tmp/kt/t256.png
# Frames to compare with lavapipe's (same seed): within noise, not bit for bit.
for s in 1 2; do
    $K render sphere --device gpu --integrator path --size 48x48 --spp 256 --env studio --seed $s --exr "$OUT/path/sphere_seed$s.exr" --noise-exr "$OUT/path/sphere_seed$s.noise.exr" --out /tmp/kt/x.png >>"$OUT/path/compare.txt" 2>&1
done
cp /tmp/kt/s1080.png "$OUT/path/spheres_1080p.png" 2>/dev/null
cat "$OUT/bench.txt"
for t in path trace report compression env_sun frame_graph; do gpu_test "$t" 200; done >"$OUT/tests.txt" 2>&1
tar czf "$OUT/logs.tgz" -C /tmp/kt --exclude='*.png' --exclude='*.exr' . 2>/dev/null
cat "$OUT/tests.txt"
