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
    cargo test --release --no-run
    for t in tests/*.rs; do
        name=$(basename "$t" .rs)
        [ "$name" = window ] && continue   # needs a display; the GPU machine has none
        cp "$(ls -t target/release/deps/"$name"-* | grep -v '\.d$' | head -1)" ".gpu/$name"
    done
    cp target/release/kagami .gpu/
    strip .gpu/kagami .gpu/[a-z]*[a-z] 2>/dev/null || true
    [ -d ../shared/book-assets ] && cp -r ../shared/book-assets .gpu/book-assets
    du -sh .gl .gpu   # with the tree, at most 64 MiB travel
    ;;
run)
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
    mkdir -p /tmp/jq /tmp/kt /tmp/report
    for f in .gpu/jq/*.deb; do dpkg -x "$f" /tmp/jq; done
    export PATH=/tmp/jq/usr/bin:$PATH LD_LIBRARY_PATH=/tmp/jq/usr/lib/x86_64-linux-gnu
    export KAGAMI_BIN=$PWD/.gpu/kagami KAGAMI_TEST_TMP=/tmp/kt KAGAMI_TEST_DEVICE=gpu KAGAMI_BOOK_ASSETS=$PWD/.gpu/book-assets
    # The plot's font: matplotlib's copy of DejaVu Sans (the machine has no fonts package).
    KAGAMI_FONT=$(python3 -c "import matplotlib,os;print(os.path.join(matplotlib.get_data_path(),'fonts/ttf/DejaVuSans.ttf'))")
    export KAGAMI_FONT
    .gpu/kagami devices >/dev/null 2>&1 || export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
    OUT=${OUT:-/tmp/out}
    mkdir -p "$OUT"
    for t in tests/*.rs; do
        name=$(basename "$t" .rs)
        [ -x ".gpu/$name" ] || continue
        echo "== $name"
        timeout 200 ".gpu/$name" --test-threads=8 >"/tmp/kt/$name.log" 2>&1
        echo "rc=$?"
        grep -E "^test result|FAILED|panicked" "/tmp/kt/$name.log" | head -5
    done >"$OUT/tests.txt" 2>&1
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
