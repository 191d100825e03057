#!/bin/bash
# A finished admission run measured on dev (docs/results.md, "The
# admission run"): RUN (default runs/wv1-v2-admission) into OUT (default
# docs/runs/v2-admission): its targets after 8 offline search steps (raw
# and joined with its templates), its answers (generator joined with the
# templates) and its generator alone (the folder less templates.json).
set -euo pipefail
cd "$(dirname "$0")/../../.."
P=${PLACER:-target/release/placer}
RUN=${1:-runs/wv1-v2-admission}
OUT=${2:-docs/runs/v2-admission}
DEV=../shared/data/world-v1/pairs/dev
mkdir -p "$OUT"
cp "$RUN/metrics.jsonl" "$OUT/"
"$P" search-step --model "$RUN" --pairs $DEV --steps 8 --join-templates --json > "$OUT/search-step-dev.json"
"$P" eval --model "$RUN" --pairs $DEV --json > "$OUT/dev.json"
alone=$(mktemp -d)
trap 'rm -rf "$alone"' EXIT
cp -r "$RUN/generator" "$RUN/classifier" "$RUN/categories.json" "$RUN/config.json" "$alone/"
"$P" eval --model "$alone" --pairs $DEV --json > "$OUT/dev-alone.json"
