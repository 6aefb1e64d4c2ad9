#!/usr/bin/env bash
# The whole test suite, on lavapipe, with every Vulkan test under the Khronos
# validation layer (synchronization validation on; any message fails the test).
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"
# CI has no GPU; make sure the CPU driver is what the tests meet even where a GPU exists.
export KAGAMI_TEST_DEVICE="${KAGAMI_TEST_DEVICE:-auto}"
start=$(date +%s)
cargo build --release --locked
cargo test --release --locked -- --test-threads=2
echo "ci/test.sh: suite finished in $(( $(date +%s) - start )) s"
