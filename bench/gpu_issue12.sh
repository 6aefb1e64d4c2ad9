#!/usr/bin/env bash
# Issue 12's measurements and the GPU test suite on the lent NVIDIA machine, as three device
# calls (each must fit the 10-minute limit), after `bench/gpu_machine.sh prepare` here:
#   bash bench/gpu_issue12.sh bench   # paths, lights, 4K dump/batch/ring: bench/*.txt + bench.txt in $OUT
#   bash bench/gpu_issue12.sh tests   # every test binary under validation: tests.txt
#   bash bench/gpu_issue12.sh more    # precompute, environment frame, scaling tables
#   bash bench/gpu_issue12.sh core    # the first two in short: paths, lights, dump, three test binaries
# Steps write their results as they finish, so a call cut off by the limit still returns them.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
export KAGAMI=$K DEVICE=gpu
mkdir -p "$OUT/bench"
step() { # step NAME TIMEOUT COMMAND...: output to $OUT/bench/NAME.txt, a line in bench.txt
    local name=$1 t=$2
    shift 2
    local s rc
    s=$(date +%s%N)
    timeout "$t" "$@" >"$OUT/bench/$name.txt" 2>&1
    rc=$?
    echo "$name rc=$rc $((($(date +%s%N) - s) / 1000000)) ms" >>"$OUT/bench.txt"
}
case "${1:-}" in
bench)
    nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv >"$OUT/bench.txt" 2>&1
    $K devices >>"$OUT/bench.txt" 2>&1
    # Compute path (visibility buffer), its G-buffer predecessor and forward, at 2 and 64
    # lights, 1080p and 4K.
    step paths 150 bash bench/gpu_output.sh paths
    # 1,000 and 10,000 random point lights at 1080p, clustered and (1,000 only) plain.
    step lights 100 bash -c "for n in 1000 10000; do $K bench spheres --device gpu --size 1920x1080 --point-lights \$n --clusters on --frames 30 --readback rgba8 --json; done; $K bench spheres --device gpu --size 1920x1080 --point-lights 1000 --clusters off --frames 10 --readback rgba8 --json"
    # The issue's 4K dump (render + display pass + PNG on disk per frame), as bench and as batch.
    step dump 90 bash bench/gpu_output.sh dump
    step batch 150 bash bench/gpu_output.sh batch
    step ring 80 bash bench/gpu_output.sh ring
    cat "$OUT/bench.txt"
    ;;
core)
    # What matters most when device time is short: the paths, the lights, the 4K dump, and
    # the tests of the display pass, the compute paths and the clusters.
    nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv >"$OUT/bench.txt" 2>&1
    step paths 120 bash bench/gpu_output.sh paths
    step lights 60 bash -c "for n in 1000 10000; do $K bench spheres --device gpu --size 1920x1080 --point-lights \$n --clusters on --frames 30 --readback rgba8 --json; done; $K bench spheres --device gpu --size 1920x1080 --point-lights 1000 --clusters off --frames 10 --readback rgba8 --json"
    for t in display compute_path; do gpu_test "$t" 90; done >"$OUT/tests.txt" 2>&1
    step dump 60 bash bench/gpu_output.sh dump
    tar czf "$OUT/logs.tgz" -C /tmp/kt .
    cat "$OUT/bench.txt" "$OUT/tests.txt"
    ;;
tiny)
    # The least: the paths, 10,000 lights, the display pass's bit-identity.
    nvidia-smi --query-gpu=name,driver_version --format=csv >"$OUT/bench.txt" 2>&1
    gpu_test display 60 >"$OUT/tests.txt" 2>&1
    step paths 120 bash bench/gpu_output.sh paths
    step lights 40 $K bench spheres --device gpu --size 1920x1080 --point-lights 10000 --clusters on --frames 30 --readback rgba8 --json
    cat "$OUT/bench.txt" "$OUT/tests.txt"
    ;;
more)
    $K devices >"$OUT/bench.txt" 2>&1
    # Issue 11's: the environment precompute and the frame with and without it.
    step precompute 60 bash -c "$K bench --device gpu --env .gpu/sky.hdr --ibl-size 256 --ibl-levels 5 --ibl-samples 1024 --precompute 20; $K bench --device gpu --env studio --precompute 20"
    step envframe 60 bash -c "for e in none studio; do $K bench spheres --device gpu --size 1920x1080 --env \$e --frames 100 --json; done"
    # The scaling tables (pixels, lights, triangles) for the three paths.
    for path in forward compute gbuffer; do
        BG=.gpu/book-assets/bg/bg.tkm step "scaling-$path" 140 bash bench/scaling.sh 20 2 --device gpu --path "$path"
    done
    cat "$OUT/bench.txt"
    ;;
tests)
    for t in ${TESTS:-$(ls /tmp/ktests)}; do gpu_test "$t" 200; done >"$OUT/tests.txt" 2>&1
    tar czf "$OUT/logs.tgz" -C /tmp/kt .
    cat "$OUT/tests.txt"
    ;;
*)
    echo "usage: $0 bench|tests|more|core|tiny" >&2
    exit 2
    ;;
esac
