#!/usr/bin/env bash
# Everything session 9 owes the NVIDIA machine, in one device call (after
# `bench/gpu_machine.sh prepare` and `xz -9 -T2 .gpu/kagami` here; carry [".gl", ".gpu"]):
#   bash bench/gpu_session9.sh
# 1. shadows (issue 21): the default scene at 1920x1080 on the shared sky, shadows on
#    and off, forward and visibility-buffer paths (median GPU pass, shadow pass);
# 2. the path tracer (issue 20): Mrays/s at 1080p and the 256² frames (bench/gpu_path.sh's);
# 3. the frame-dump work's owed numbers (gpu_issue12.sh core: paths, lights, 4K dump);
# 4. tests under validation: shadows, path, frame_graph, compute_path, trace.
# Everything is written under $OUT; bench.txt is the summary.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
mkdir -p "$OUT/s9"
{
    nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv
    $K devices
} >"$OUT/bench.txt" 2>&1
step() { # step NAME TIMEOUT COMMAND...: output to $OUT/s9/NAME.txt, its summary lines in bench.txt
    local name=$1 t=$2
    shift 2
    local s rc
    s=$(date +%s%N)
    timeout "$t" "$@" >"$OUT/s9/$name.txt" 2>&1
    rc=$?
    echo "== $name rc=$rc $((($(date +%s%N) - s) / 1000000)) ms" >>"$OUT/bench.txt"
    grep -E "GPU pass|shadow pass|occlusion|visibility pass|classify|GPU display|Mrays|rays/s|noise|wall|total:|^shadows:" "$OUT/s9/$name.txt" >>"$OUT/bench.txt"
}
sky=.gpu/sky.hdr
B="bench spheres --device gpu --size 1920x1080 --frames 60 --warmup 5 --env $sky"
# Alternated, so that clocks and heat treat both alike.
for round in 1 2; do
    step "shadows_on_$round" 60 $K $B
    step "shadows_off_$round" 60 $K $B --shadows off
done
step ao_only 60 $K $B --shadows off
step shadows_only 60 $K $B --ao off
step none 60 $K $B --shadows off --ao off
step shadows_compute_on 60 $K $B --path compute
step shadows_compute_off 60 $K $B --path compute --shadows off
step shadows_4096 60 $K $B --shadow-map-size 4096
step shadows_1024 60 $K $B --shadow-map-size 1024
step shadows_point 60 $K bench spheres --device gpu --size 1920x1080 --frames 60 --warmup 5 --light point=0,3,2,color=30 --light spot=2,3,2,dir=-0.5,-1,-0.5,color=30
duck=.gpu/gltf-samples/Duck/glTF-Binary/Duck.glb
[ -f "$duck" ] || duck=$(ls .gpu/gltf-samples/Duck/glTF*/Duck.gl* | head -1)
tt=.gpu/gltf-samples/TransmissionTest/glTF-Binary/TransmissionTest.glb
step path_spheres_1080p 90 $K bench spheres --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step path_duck_1080p 90 $K bench "$duck" --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step path_transmission_1080p 90 $K bench "$tt" --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step path_sky_1080p 90 $K bench spheres --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3 --env $sky
step path_spheres_256 60 $K render spheres --device gpu --integrator path --size 256x256 --spp 64 --stats --out /tmp/kt/s256.png
step path_transmission_256 60 $K render "$tt" --device gpu --integrator path --size 256x256 --spp 64 --stats --out /tmp/kt/t256.png
for s in 1 2; do
    $K render sphere --device gpu --integrator path --size 48x48 --spp 256 --env studio --seed $s --exr "$OUT/s9/sphere_seed$s.exr" --noise-exr "$OUT/s9/sphere_seed$s.noise.exr" --out /tmp/kt/x.png >>"$OUT/s9/compare.txt" 2>&1
done
# A frame to look at: the default scene with shadows on the sky, and the ellipse test's.
$K render spheres --device gpu --size 1280x720 --env $sky --out "$OUT/s9/spheres_sky.png" >>"$OUT/s9/frames.txt" 2>&1
# The environment prefilter (issue 12's owed <= 10 ms), as bench/gpu_ibl.sh times it.
step precompute_sky 60 $K bench --device gpu --env $sky --ibl-size 256 --ibl-levels 5 --ibl-samples 1024 --precompute 20
grep -E "ms|prefilter|irradiance|total" "$OUT/s9/precompute_sky.txt" | head -12 >>"$OUT/bench.txt"
cat "$OUT/bench.txt"
# Its own $OUT (it writes a bench.txt of its own).
mkdir -p "$OUT/owed"
OUT="$OUT/owed" timeout 150 bash bench/gpu_issue12.sh core >"$OUT/s9/owed.txt" 2>&1
echo "== owed_core rc=$?" >>"$OUT/bench.txt"
for t in shadows path frame_graph compute_path trace; do gpu_test "$t" 150; done >"$OUT/tests.txt" 2>&1
tar czf "$OUT/logs.tgz" -C /tmp/kt --exclude='*.png' --exclude='*.exr' . 2>/dev/null
cat "$OUT/tests.txt"
