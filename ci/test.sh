#!/usr/bin/env bash
# The whole test suite, on lavapipe, with every Vulkan test under the Khronos
# validation layer (synchronization validation on; any message fails the test).
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"
# KAGAMI_TEST_DEVICE=gpu (or cpu, or an index) picks the device the render tests use;
# unset, they use --device auto (lavapipe in CI, which has no GPU).
start=$(date +%s)
# Tests whose data is missing append a line here (and fail instead under CI=true).
export KAGAMI_SKIP_LOG="$PWD/target/skipped-tests.log"
mkdir -p target && : > "$KAGAMI_SKIP_LOG"
cargo build --release --locked
status=0
# --no-fail-fast: every test binary runs, so one red run lists every failure.
cargo test --release --locked --no-fail-fast -- --test-threads=2 || status=$?
skipped=$(wc -l < "$KAGAMI_SKIP_LOG")
if [ "$skipped" -gt 0 ]; then
    echo "ci/test.sh: $skipped test(s) SKIPPED for missing data:"
    sed 's/^/  /' "$KAGAMI_SKIP_LOG"
else
    echo "ci/test.sh: 0 tests skipped"
fi
echo "ci/test.sh: suite finished in $(( $(date +%s) - start )) s"
exit $status
