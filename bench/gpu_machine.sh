#!/usr/bin/env bash
# Running kagami's test suite and benchmarks on the lent NVIDIA machine (device tool),
# which has the driver but no Vulkan loader, no validation layer, no Rust and no jq.
#
#   bench/gpu_machine.sh prepare   # here: builds, fills .gpu/ and .gl/ (both git-excluded)
#   bench/gpu_machine.sh run       # there: the command of a device `run` with carry [".gl", ".gpu"]
#
# `run` writes tests.txt (one block per test binary), report.md/.png, furnace.txt and
# compare.md (forward against the visibility buffer and the G-buffer path, fp32 against fp16) into $OUT. Everything renders
# with KAGAMI_TEST_DEVICE=gpu under --validation (the layer travels in .gl/).
set -uo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
prepare)
    set -e
    grep -qx '/.gl/' .git/info/exclude || echo /.gl/ >>.git/info/exclude
    grep -qx '/.gpu/' .git/info/exclude || echo /.gpu/ >>.git/info/exclude
    o='-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/amd64'
    rm -rf .gpu
    mkdir -p .gl .gpu/jq /tmp/amd64/partial
    # shellcheck disable=SC2086 # $o is several options
    apt-get $o update >/dev/null
    # shellcheck disable=SC2086
    (cd .gl && apt-get $o download libvulkan1 vulkan-validationlayers libegl1 libglvnd0 >/dev/null)
    # shellcheck disable=SC2086
    (cd .gpu/jq && apt-get $o download jq libjq1 libonig5 >/dev/null)
    cargo build --release
    cargo test --release --no-run
    mkdir -p /tmp/gpu-tests && rm -f /tmp/gpu-tests/*
    for t in tests/*.rs; do
        name=$(basename "$t" .rs)
        [ "$name" = window ] && continue   # needs a display; the GPU machine has none
        cp "$(ls -t target/release/deps/"$name"-* | grep -v '\.d$' | head -1)" "/tmp/gpu-tests/$name"
    done
    strip /tmp/gpu-tests/* 2>/dev/null || true
    # The test binaries share most of their code: xz packs 60 MB of them into about 4 MB.
    tar cf - -C /tmp/gpu-tests . | xz -9 -T2 >.gpu/tests.tar.xz
    cp target/release/kagami .gpu/
    strip .gpu/kagami 2>/dev/null || true
    [ -d ../shared/book-assets ] && cp -r ../shared/book-assets .gpu/book-assets
    [ -d ../shared/gltf-samples ] && cp -r ../shared/gltf-samples .gpu/gltf-samples
    cp ../shared/environments/*.hdr .gpu/sky.hdr 2>/dev/null || true
    du -sh .gl .gpu   # with the tree, at most 64 MiB travel
    ;;
run)
    # shellcheck source=bench/gpu_env.sh
    . bench/gpu_env.sh
    for t in /tmp/ktests/*; do gpu_test "$(basename "$t")"; done >"$OUT/tests.txt" 2>&1
    .gpu/kagami report --device gpu --out /tmp/report >/tmp/kt/report_cmd.log 2>&1 && cp /tmp/report/report.md /tmp/report/report.png "$OUT/"
    for m in lambert simple disney standard; do .gpu/kagami furnace --shading $m --smoothness 0.5 --metallic 0 --albedo 1 --device gpu; done >"$OUT/furnace.txt" 2>&1
    export KAGAMI=.gpu/kagami KAGAMI_BENCH_FLAGS="--device gpu"
    for n in 2 64; do
        bash bench/compare.sh "spheres --size 1920x1080 --lights $n --shading standard" 2 30 -- "--path forward" "--path compute" "--path gbuffer" "--precision f16"
        echo
    done >"$OUT/compare.md" 2>&1
    tar czf "$OUT/logs.tgz" -C /tmp/kt .
    cat "$OUT/tests.txt"
    ;;
*)
    echo "usage: $0 prepare|run" >&2
    exit 2
    ;;
esac
