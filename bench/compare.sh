#!/usr/bin/env bash
# Side-by-side GPU times of kagami variants on one scene: every variant runs once per
# round, rounds one after another, so that a change in the machine's load spreads over
# every variant. Prints a Markdown table: median of the rounds' GPU medians, the
# smallest frame seen, the compute path's two passes, the wall frame, and each
# variant's ratio to the first.
# Usage: bench/compare.sh "SCENE ARGS" [ROUNDS] [FRAMES] -- "VARIANT FLAGS" "VARIANT FLAGS"...
#   e.g. bench/compare.sh "spheres --size 1920x1080 --lights 64 --shading standard" 3 50 -- \
#        "--precision f32" "--precision f16"
# Extra flags for every run (e.g. --device gpu) go in KAGAMI_BENCH_FLAGS.
set -euo pipefail
cd "$(dirname "$0")/.."
BASE=$1
shift
ROUNDS=3
FRAMES=50
if [ "${1:-}" != "--" ]; then ROUNDS=$1; shift; fi
if [ "${1:-}" != "--" ]; then FRAMES=$1; shift; fi
[ "${1:-}" = "--" ] || { echo "usage: $0 \"SCENE ARGS\" [ROUNDS] [FRAMES] -- \"VARIANT\"..." >&2; exit 2; }
shift
VARIANTS=("$@")
[ ${#VARIANTS[@]} -ge 1 ] || { echo "$0: no variants" >&2; exit 2; }
KAGAMI=${KAGAMI:-target/release/kagami}
read -r -a FLAGS <<<"${KAGAMI_BENCH_FLAGS:-}"
command -v jq >/dev/null || { echo "compare.sh needs jq (apt-get install jq)" >&2; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

for round in $(seq "$ROUNDS"); do
    for i in "${!VARIANTS[@]}"; do
        # shellcheck disable=SC2086 # the arguments are words on purpose
        "$KAGAMI" bench $BASE ${VARIANTS[$i]} --frames "$FRAMES" --warmup 5 --json "${FLAGS[@]}" | jq -c . >>"$TMP/$i.jsonl"
    done
done
echo "scene: \`$BASE\`; device: $(jq -r '.device' <"$TMP/0.jsonl" | head -1); $ROUNDS rounds of $FRAMES frames (after 5 warm-up); load average $(uptime | sed 's/.*load average: //')"
echo
echo "| variant | GPU ms (median of round medians) | GPU min | geometry / shading ms (compute paths) | frame ms (wall, median) | GPU ratio to the first |"
echo "|---|---|---|---|---|---|"
first=""
for i in "${!VARIANTS[@]}"; do
    med=$(jq -s 'def med: sort | if length % 2 == 1 then .[length / 2 | floor] else (.[length / 2 - 1] + .[length / 2]) / 2 end; map(.gpu_ms.median) | med' "$TMP/$i.jsonl")
    [ -n "$first" ] || first=$med
    jq -s -r --arg v "${VARIANTS[$i]}" --argjson med "$med" --argjson first "$first" '
        def med: sort | if length % 2 == 1 then .[length / 2 | floor] else (.[length / 2 - 1] + .[length / 2]) / 2 end;
        def r3: . * 1000 | round / 1000;
        def split: if .[0].gpu_gbuffer_ms == null then "–" else "\(map(.gpu_gbuffer_ms.median) | med | r3) / \(map(.gpu_shade_ms.median) | med | r3)" end;
        "| `\($v)` | \($med | r3) | \(map(.gpu_ms.min) | min | r3) | \(split) | \(map(.frame_ms.median) | med | r3) | \($med / $first | r3) |"
    ' "$TMP/$i.jsonl"
done
