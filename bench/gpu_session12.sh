#!/usr/bin/env bash
# What sessions 11 and 12 owe the NVIDIA machine, in one device call of at most 10
# minutes (after `bench/gpu_machine.sh prepare` and `xz -9 -T2 .gpu/kagami` here; carry
# [".gl", ".gpu"]):
#   bash bench/gpu_session12.sh
# 0. the skinning pass (issue 23): a 102,400-vertex, 16-joint skin (bench/skinned_tube.py)
#    at 1920x1080, --skinning gpu (the pass's GPU ms) against cpu (posed at load);
# 1. shadows and GTAO (issue 21): the default scene at 1920x1080 on the shared sky, on and
#    off, alternated (median GPU pass, shadow and occlusion passes);
# 2. the path tracer (issue 20): Mrays/s at 1080p on the default scene and TransmissionTest;
# 3. transmission's cost (issue 22): TransmissionTest at 1080p forward (it transmits)
#    against --path compute (drawn opaque);
# 4. tests under validation: transmission, anisotropy, iridescence, material_variants,
#    shadows, path, frame_graph, animation.
# Everything is written under $OUT; bench.txt is the summary.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
mkdir -p "$OUT/s11"
python3 bench/skinned_tube.py /tmp/tube.glb >"$OUT/s11/tube.txt" 2>&1
{
    nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv
    $K devices
} >"$OUT/bench.txt" 2>&1
step() { # step NAME TIMEOUT COMMAND...: output to $OUT/s11/NAME.txt, its summary lines in bench.txt
    local name=$1 t=$2
    shift 2
    local s rc
    s=$(date +%s%N)
    timeout "$t" "$@" >"$OUT/s11/$name.txt" 2>&1
    rc=$?
    echo "== $name rc=$rc $((($(date +%s%N) - s) / 1000000)) ms" >>"$OUT/bench.txt"
    grep -E "GPU pass|skinning pass|shadow pass|occlusion|GPU display|Mrays|rays/s|noise|wall|total:|^shadows:|^  (shadows|ao |gtao|forward|background|skin)" "$OUT/s11/$name.txt" >>"$OUT/bench.txt"
}
sky=.gpu/sky.hdr
for round in 1 2; do
    step "skin_gpu_$round" 60 $K bench /tmp/tube.glb --device gpu --time 1 --skinning gpu --size 1920x1080 --frames 60 --warmup 5
    step "skin_cpu_$round" 60 $K bench /tmp/tube.glb --device gpu --time 1 --skinning cpu --size 1920x1080 --frames 60 --warmup 5
done
B="bench spheres --device gpu --size 1920x1080 --frames 60 --warmup 5 --env $sky --passes"
for round in 1 2; do
    step "both_$round" 60 $K $B
    step "none_$round" 60 $K $B --shadows off --ao off
done
step shadows_only 60 $K $B --ao off
step ao_only 60 $K $B --shadows off
tt=.gpu/gltf-samples/TransmissionTest/glTF-Binary/TransmissionTest.glb
for round in 1 2; do
    step "transmission_forward_$round" 60 $K bench "$tt" --device gpu --size 1920x1080 --frames 60 --warmup 5
    step "transmission_opaque_$round" 60 $K bench "$tt" --device gpu --size 1920x1080 --frames 60 --warmup 5 --path compute
done
step path_spheres_1080p 90 $K bench spheres --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
step path_transmission_1080p 90 $K bench "$tt" --device gpu --integrator path --size 1920x1080 --frames 30 --warmup 3
$K render "$tt" --device gpu --size 1280x720 --validation --out "$OUT/s11/transmission.png" >>"$OUT/s11/frames.txt" 2>&1
$K render spheres --device gpu --size 1280x720 --env $sky --validation --out "$OUT/s11/spheres_sky.png" >>"$OUT/s11/frames.txt" 2>&1
cat "$OUT/bench.txt"
for t in texture_levels animation transmission anisotropy iridescence material_variants shadows path frame_graph; do gpu_test "$t" 120; done >"$OUT/tests.txt" 2>&1
tar czf "$OUT/logs.tgz" -C /tmp/kt --exclude='*.png' --exclude='*.exr' . 2>/dev/null
cat "$OUT/tests.txt"
