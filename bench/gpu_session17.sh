#!/usr/bin/env bash
# Session 17's device call (after `bash bench/gpu_machine.sh prepare && xz -9 -T2 -f
# .gpu/kagami` here; carry [".gl", ".gpu"]): `bash bench/gpu_session17.sh`.
# 1. the ten test binaries that failed on NVIDIA in session 16 (ao, compute_path,
#    gltf_shading: the passes covering other pixels; trace, probe, gltf_features,
#    golden, harness, batch, cli_errors), with their messages;
# 2. the frames behind them, for a look here: forward, visibility buffer and G-buffer
#    EXRs of the compute_path cases, the built-in suite's frames and diffs against
#    lavapipe's goldens, the probe's whole report;
# 3. the rest of the suite, while the call's time lasts.
# `bash bench/gpu_session17.sh verify`: the failed binaries again after their fixes, and
# the shipped conformance suite's frames.
# Everything goes into $OUT/all.tgz; tests.txt is the summary.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/gpu_env.sh
. bench/gpu_env.sh
K=$PWD/.gpu/kagami
W=/tmp/s17
mkdir -p $W/frames
start=$(date +%s)
{
    nvidia-smi --query-gpu=name,driver_version --format=csv
    $K devices
} >"$OUT/tests.txt" 2>&1
if [ "${1:-}" = verify ]; then
    # The second call: the binaries that failed, after their fixes, and the shipped
    # conformance suite's frames and differences (TextureSettingsTest).
    for t in ${VERIFY_TESTS:-gltf_shading trace golden harness batch cli_errors shadows gltf_features}; do
        echo "== $t"
        timeout 200 "/tmp/ktests/$t" --test-threads=8 --nocapture >"/tmp/kt/$t.log" 2>&1
        echo "rc=$?"
        grep -E "^test result|panicked|SKIPPED|rays, |hits: " -A2 "/tmp/kt/$t.log" | grep -v "^note:\|stack backtrace\|^--" | cut -c1-500 | head -24
    done >>"$OUT/tests.txt" 2>&1
    $K batch gltf-samples --device gpu --models .gpu/gltf-samples --out $W/suite >$W/suite.txt 2>&1
    echo "suite rc=$?" >>$W/suite.txt
    cp /tmp/kt/*.log $W/ 2>/dev/null
    tar czf "$OUT/all.tgz" -C $W --exclude='*.exr' . 2>/dev/null
    cat "$OUT/tests.txt" $W/suite.txt
    exit 0
fi
first="ao compute_path gltf_shading trace probe gltf_features golden harness batch cli_errors"
for t in $first; do
    echo "== $t"
    timeout 200 "/tmp/ktests/$t" --test-threads=8 --nocapture >"/tmp/kt/$t.log" 2>&1
    echo "rc=$?"
    grep -E "^test result|panicked|SKIPPED|rays, |hits: " -A2 "/tmp/kt/$t.log" | grep -v "^note:\|stack backtrace\|^--" | cut -c1-500 | head -24
done >>"$OUT/tests.txt" 2>&1
# The frames behind compute_path's cases (its own arguments).
r="render spheres --device gpu --size 321x179 --stats --shadows off"
for p in forward compute gbuffer; do
    $K $r --shading lambert --env studio --background env --path $p --exr $W/frames/studio-$p.exr --out $W/frames/studio-$p.png >>$W/frames/log.txt 2>&1
    $K $r --env none --no-specialize --light dir=0,-1,0,color=1 --light dir=1,-1,0,color=0.5 --light dir=0,-1,-1,color=2 --path $p --exr $W/frames/generic-$p.exr --out $W/frames/generic-$p.png >>$W/frames/log.txt 2>&1
done
$K batch assets/scenarios/builtin.json --device gpu --goldens tests/golden --out $W/builtin >$W/builtin.txt 2>&1
$K probe --device gpu >$W/probe.txt 2>&1
echo "== diagnostics done at $(($(date +%s) - start)) s" >>"$OUT/tests.txt"
for t in /tmp/ktests/*; do
    n=$(basename "$t")
    case " $first " in *" $n "*) continue ;; esac
    [ $(($(date +%s) - start)) -gt 470 ] && { echo "== $n not run (time)"; continue; }
    gpu_test "$n" 120
done >>"$OUT/tests.txt" 2>&1
cp /tmp/kt/*.log $W/ 2>/dev/null
for d in compute-path-env compute-path-generic gltf-occlusion; do cp -r "/tmp/kt/$d" $W/ 2>/dev/null; done
tar czf "$OUT/all.tgz" -C $W . 2>/dev/null
cat "$OUT/tests.txt"
