#!/usr/bin/env bash
# The image-based-lighting checks and benchmarks on the lent NVIDIA machine (after
# `bench/gpu_machine.sh prepare` here, with the sample sky copied to .gpu/sky.hdr):
# the IBL-related test binaries under validation, the environment precompute's GPU
# time (bench --precompute) and the frame cost with and without an environment.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=.gpu/kagami
for t in ${TESTS:-ibl compute_path golden punctual_lights gltf_features gltf_shading stability analytic probe furnace variants reflect}; do gpu_test "$t" 300; done >"$OUT/tests.txt" 2>&1
{
    for s in 1024 256; do
        $K bench --device gpu --env .gpu/sky.hdr --ibl-size 256 --ibl-levels 5 --ibl-samples $s --precompute 20
        echo
    done
    $K bench --device gpu --env studio --precompute 20
} >"$OUT/precompute.txt" 2>&1
{
    for size in 1280x720 1920x1080; do
        for e in none studio; do
            $K bench spheres --device gpu --size $size --env $e --frames 100
            echo
        done
    done
} >"$OUT/frame.txt" 2>&1
$K render --device gpu --validation --env .gpu/sky.hdr --out "$OUT/sky.png" --stats >"$OUT/render.txt" 2>&1
tar czf "$OUT/logs.tgz" -C /tmp/kt .
cat "$OUT/tests.txt" "$OUT/precompute.txt"
