#!/usr/bin/env bash
# Issue 12's NVIDIA measurements, one command each (run from the repository root on the
# GPU machine, after bench/gpu_machine.sh's set-up; KAGAMI=path overrides the binary).
#   bench/gpu_output.sh dump      # 3840x2160 spheres: render + display pass + PNG per frame
#   bench/gpu_output.sh batch     # the same as a batch writing PNG + EXR per frame to disk
#   bench/gpu_output.sh ring      # ring 1 against ring 2 at 4K (what the overlap hides)
#   bench/gpu_output.sh paths     # forward, compute (visibility buffer) and gbuffer at 2 and 64 lights, 1080p and 4K
set -euo pipefail
cd "$(dirname "$0")/.."
K=${KAGAMI:-target/release/kagami}
D=${DEVICE:-gpu}
case "${1:-}" in
dump)
    # Each frame's PNG written to disk (the issue's "PNG on disk per frame"); frame_ms is the
    # steady per-frame cost, encode_ms the host's PNG encode + write.
    tmp=$(mktemp -d)
    "$K" bench spheres --device "$D" --size 3840x2160 --frames 50 --warmup 5 --ring 2 --readback png --write "$tmp" --json
    du -sh "$tmp"
    rm -rf "$tmp"
    ;;
ring)
    for r in 1 2 3; do
        "$K" bench spheres --device "$D" --size 3840x2160 --frames 50 --warmup 5 --ring "$r" --readback png --json
    done
    ;;
batch)
    tmp=$(mktemp -d)
    size=${SIZE:-3840x2160}
    w=${size%x*} h=${size#*x}
    # 20 scenarios of the spheres frame (orbit steps), the PNG of each written to disk, and
    # the EXR as none, half and f32.
    {
        echo '{"scenarios": ['
        for i in $(seq 0 19); do
            sep=$([ "$i" -lt 19 ] && echo , || true)
            echo "{\"name\": \"s$i\", \"model\": \"spheres\", \"dimensions\": {\"width\": $w, \"height\": $h}, \"orbit\": {\"theta\": $((i * 18))}}$sep"
        done
        echo ']}'
    } >"$tmp/batch.json"
    for exr in none half f32; do
        rm -rf "$tmp/out"
        start=$(date +%s%N)
        "$K" batch "$tmp/batch.json" --device "$D" --out "$tmp/out" --update --goldens "$tmp/goldens" --exr "$exr" | tail -2
        end=$(date +%s%N)
        echo "--exr $exr: 20 frames at ${w}x${h}: $(((end - start) / 20000000)) ms per frame (process total, start-up included)"
        du -sh "$tmp/out"
    done
    rm -rf "$tmp"
    ;;
paths)
    for size in 1920x1080 3840x2160; do
        for lights in 2 64; do
            for path in forward compute gbuffer; do
                "$K" bench spheres --device "$D" --size "$size" --lights "$lights" --path "$path" --frames 50 --readback rgba8 --json
            done
        done
    done
    ;;
*)
    echo "usage: bench/gpu_output.sh dump|ring|batch|paths" >&2
    exit 2
    ;;
esac
