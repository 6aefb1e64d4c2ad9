# Sourced by the scripts that run on the lent NVIDIA machine (bench/gpu_machine.sh run,
# bench/gpu_ibl.sh, bench/gpu_issue12.sh), from the repository root, after
# `bench/gpu_machine.sh prepare` here filled .gl/ and .gpu/ (carry both). That machine has
# the driver but no Vulkan loader, no validation layer, no Rust and no jq: this unpacks
# them, unpacks the test binaries, and exports what the tests and benchmarks read.
for f in .gl/*.deb; do dpkg -x "$f" /; done
# The kagami binary may travel xz-packed (over 27 MB stripped, it would not fit the 64 MiB
# beside the tests and the samples): python's lzma unpacks it.
if [ -f .gpu/kagami.xz ] && [ ! -x .gpu/kagami ]; then
    python3 -c "import lzma,shutil; shutil.copyfileobj(lzma.open('.gpu/kagami.xz'), open('.gpu/kagami','wb'))" && chmod +x .gpu/kagami
fi
ldconfig
mkdir -p /tmp/jq /tmp/kt /tmp/report /tmp/ktests
for f in .gpu/jq/*.deb; do dpkg -x "$f" /tmp/jq; done
# The test binaries travel as one xz tarball (they share most of their code: 60 MB -> 4 MB);
# python's lzma reads it where tar has no xz.
[ -f .gpu/tests.tar.xz ] && python3 -c "import tarfile; tarfile.open('.gpu/tests.tar.xz').extractall('/tmp/ktests')"
export PATH=/tmp/jq/usr/bin:$PATH LD_LIBRARY_PATH=/tmp/jq/usr/lib/x86_64-linux-gnu
export KAGAMI_BIN=$PWD/.gpu/kagami KAGAMI_TEST_TMP=/tmp/kt KAGAMI_TEST_DEVICE=gpu
export KAGAMI_BOOK_ASSETS=$PWD/.gpu/book-assets KAGAMI_GLTF_SAMPLES=$PWD/.gpu/gltf-samples
# The plot's font: matplotlib's copy of DejaVu Sans (the machine has no fonts package).
KAGAMI_FONT=$(python3 -c "import matplotlib,os;print(os.path.join(matplotlib.get_data_path(),'fonts/ttf/DejaVuSans.ttf'))" 2>/dev/null)
export KAGAMI_FONT
.gpu/kagami devices >/dev/null 2>&1 || export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
OUT=${OUT:-/tmp/out}
mkdir -p "$OUT"
export OUT
# gpu_test NAME [TIMEOUT]: one test binary, its summary lines on stdout, its log in /tmp/kt.
gpu_test() {
    echo "== $1"
    timeout "${2:-200}" "/tmp/ktests/$1" --test-threads=8 >"/tmp/kt/$1.log" 2>&1
    echo "rc=$?"
    grep -E "^test result|FAILED|panicked|SKIPPED" "/tmp/kt/$1.log" | head -8
}
