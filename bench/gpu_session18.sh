#!/usr/bin/env bash
# Session 18's device call: `bash bench/gpu_session18.sh` in a device run with carry
# [".gl", ".gpu"] (about 58 MB), after, here:
#   bash bench/gpu_machine.sh prepare && xz -9 -T2 -f .gpu/kagami
#   git worktree add /tmp/old c045f67 && (cd /tmp/old && cargo build --release)
#   cp /tmp/old/target/release/kagami .gpu/kagami-old && strip .gpu/kagami-old && xz -9 -T2 -f .gpu/kagami-old
# (c045f67: the head before the depth-only prepass). Without .gpu/kagami-old.xz the
# "old" runs are skipped and said so.
# 1. The occlusion's prepass drawn as depth alone, then ao_inputs.comp (new) against the
#    prepass that drew normals and depths as colour (old), and the compute paths reading
#    the geometry pass's depth (no prepass): bench --passes at 1920x1080 on the sky,
#    old and new alternated, each with and without shadows and occlusion.
# 2. The measurement owed since session 17: the prepass by tessellation (16, 64, 128)
#    and by frame size (960x540, 1920x1080).
# 3. Issue 12's 10,000 clustered point lights on the compute path (only forward had
#    been measured: 566 ms).
# 3b. Issue 20: the path tracer's Mrays/s on TransmissionTest and spheres by path length.
# 4. The test binaries whose shaders changed (ao, compute_path, gltf_shading, shadows,
#    bench), under validation.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
O=$PWD/.gpu/kagami-old
[ -f .gpu/kagami-old.xz ] && [ ! -x "$O" ] && python3 -c "import lzma,shutil; shutil.copyfileobj(lzma.open('.gpu/kagami-old.xz'), open('$O','wb'))" && chmod +x "$O"
sky=$PWD/.gpu/sky.hdr
start=$(date +%s)
R=$OUT/bench.txt
{
    nvidia-smi --query-gpu=name,driver_version --format=csv
    $K devices
} >"$R" 2>&1
# Without the old binary its runs print their headers and nothing else.
[ -x "$O" ] || { echo "no .gpu/kagami-old.xz: the old binary's runs are skipped" >>"$R"; O=true; }
# One bench run's GPU lines: the whole frame and every pass.
b() {
    local tag=$1
    shift
    echo "== $tag"
    timeout 90 "$@" --device gpu --frames 60 --warmup 5 --passes 2>&1 | grep -E "GPU pass|^  [a-z]|error|panicked" | head -20
}
B="bench spheres --size 1920x1080 --env $sky"
for round in 1 2; do
    for p in forward compute; do
        b "old $p both round $round" $O $B --path $p
        b "new $p both round $round" $K $B --path $p
        b "new $p none round $round" $K $B --path $p --shadows off --ao off
    done
done >>"$R"
echo "== part 1 done at $(($(date +%s) - start)) s" >>"$R"
for t in 16 64 128; do
    b "new forward tessellation $t" $K $B --tessellation $t
    b "old forward tessellation $t" $O $B --tessellation $t
done >>"$R"
b "new forward 960x540" $K bench spheres --size 960x540 --env "$sky" >>"$R"
b "old forward 960x540" $O bench spheres --size 960x540 --env "$sky" >>"$R"
echo "== part 2 done at $(($(date +%s) - start)) s" >>"$R"
for n in 1000 10000; do
    for p in compute forward; do
        echo "== $p $n point lights"
        timeout 90 $K bench spheres --device gpu --size 1920x1080 --point-lights $n --clusters on --frames 30 --warmup 3 --path $p 2>&1 | grep -E "GPU pass|error|panicked" | head -4
    done
done >>"$R"
echo "== part 3 done at $(($(date +%s) - start)) s" >>"$R"
# Issue 20: where TransmissionTest's rays go (155 Mrays/s against 945 on spheres): by
# path length, and the same model with its textures' mip 0 against the spheres.
tt=.gpu/gltf-samples/TransmissionTest/glTF-Binary/TransmissionTest.glb
for mb in 1 4 12; do
    echo "== path TransmissionTest max-bounces $mb"
    timeout 60 $K bench "$tt" --device gpu --integrator path --size 1920x1080 --frames 20 --warmup 3 --max-bounces $mb 2>&1 | grep -E "^(trace|bvh|rays|pass GPU)|Mrays|error" | head -6
    echo "== path spheres max-bounces $mb"
    timeout 60 $K bench spheres --device gpu --integrator path --size 1920x1080 --frames 20 --warmup 3 --max-bounces $mb 2>&1 | grep -E "^(trace|bvh|rays|pass GPU)|Mrays|error" | head -6
done >>"$R"
echo "== part 3b done at $(($(date +%s) - start)) s" >>"$R"
for t in ao compute_path gltf_shading shadows bench; do
    [ $(($(date +%s) - start)) -gt 500 ] && { echo "== $t not run (time)"; continue; }
    gpu_test "$t" 150
done >>"$R" 2>&1
for t in ao compute_path gltf_shading shadows bench; do
    grep -E "panicked|FAILED|left:|right:|pixels|worst" -A3 "/tmp/kt/$t.log" 2>/dev/null | cut -c1-400 | head -30 >"$OUT/$t.fail.txt"
done
cat "$R"
