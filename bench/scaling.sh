#!/usr/bin/env bash
# Scaling tables for docs/performance.md: GPU time (timestamps around the forward pass)
# against pixel count, light count and triangle count, from `kagami bench --json`.
# Every configuration runs once per round, rounds one after another, so that a change
# in the machine's load spreads over all rows instead of landing on a few; a row gives
# the median of its rounds' medians and the smallest frame seen. Prints Markdown.
# Usage: bench/scaling.sh [FRAMES] [ROUNDS] [extra kagami bench flags, e.g. --device gpu]
set -euo pipefail
cd "$(dirname "$0")/.."
FRAMES=${1:-25}
ROUNDS=${2:-3}
shift 2 || shift $# || true
EXTRA=("$@")
KAGAMI=${KAGAMI:-target/release/kagami}
BG=${BG:-../shared/book-assets/bg/bg.tkm}
command -v jq >/dev/null || { echo "scaling.sh needs jq (apt-get install jq)" >&2; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# table|label|kagami bench arguments. Every row has two hemisphere lights unless it
# varies the light count, so rows of different tables compare.
CONFIGS=()
for size in 640x360 1280x720 1920x1080 3840x2160; do
    CONFIGS+=("pixels|spheres $size|spheres --size $size --lights 2")
done
for n in 1 2 4 8 16 32 64; do
    CONFIGS+=("lights|spheres --lights $n|spheres --size 1280x720 --lights $n")
done
for k in 16 32 64 128 256 512; do
    CONFIGS+=("triangles|spheres --tessellation $k|spheres --size 1280x720 --lights 2 --tessellation $k")
done
if [ -f "$BG" ]; then
    # The automatic framing sees the level edge-on (about 1% of the pixels covered); the
    # second view looks down on the whole level from the same distance (about 3%).
    CONFIGS+=("triangles|cave background (bg.tkm), automatic framing|$BG --size 1280x720 --lights 2")
    CONFIGS+=("triangles|cave background (bg.tkm), from above|$BG --size 1280x720 --lights 2 --camera eye=-4489,11985,9709,target=-4489,295,2959")
fi

echo "uptime at the start: $(uptime)"
for round in $(seq "$ROUNDS"); do
    for i in "${!CONFIGS[@]}"; do
        IFS='|' read -r _ _ args <<<"${CONFIGS[$i]}"
        # shellcheck disable=SC2086 # the arguments are words on purpose
        "$KAGAMI" bench $args --frames "$FRAMES" --warmup 3 --json "${EXTRA[@]}" | jq -c . >>"$TMP/$i.jsonl"
    done
done
echo "device: $(jq -r '.device + " (" + .device_kind + ")"' <"$TMP/0.jsonl" | head -1); $ROUNDS rounds of $FRAMES frames (after 3 warm-up) per row"
echo "uptime at the end: $(uptime)"

header() {
    echo
    echo "### $1"
    echo
    echo "| config | size | triangles | lights | GPU ms (median of round medians) | GPU min | copy to host ms | frame ms (wall, median) | load (1 min, per round) |"
    echo "|---|---|---|---|---|---|---|---|---|"
}

shown=""
for i in "${!CONFIGS[@]}"; do
    IFS='|' read -r table label _ <<<"${CONFIGS[$i]}"
    if [ "$table" != "$shown" ]; then
        case $table in
            pixels) header "GPU time against pixel count (spheres, 2 lights)" ;;
            lights) header "GPU time against light count (spheres, 1280x720)" ;;
            triangles) header "GPU time against triangle count (1280x720, 2 lights)" ;;
        esac
        shown=$table
    fi
    jq -s -r --arg l "$label" '
        def med: sort | if length % 2 == 1 then .[length / 2 | floor] else (.[length / 2 - 1] + .[length / 2]) / 2 end;
        def r2: . * 100 | round / 100;
        "| \($l) | \(.[0].size.width)x\(.[0].size.height) | \(.[0].triangles) | \(.[0].lights) | \(map(.gpu_ms.median) | med | r2) | \(map(.gpu_ms.min) | min | r2) | \(map(.gpu_copy_ms.median) | med | r2) | \(map(.frame_ms.median) | med | r2) | \(map(.load_average[0] | tostring) | join(", ")) |"
    ' "$TMP/$i.jsonl"
done
