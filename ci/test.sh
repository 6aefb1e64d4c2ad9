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
cargo build --release --locked
cargo test --release --locked -- --test-threads=2
echo "ci/test.sh: suite finished in $(( $(date +%s) - start )) s"
