#!/bin/bash
# Other classifiers beside the admission run's generator (docs/results.md,
# "The admission run"): as docs/runs/or-modes/classifiers/run.sh, with
# runs/wv1-v2-admission's generator, templates and config, 8 steps on dev.
# Its own classifier's figures are ../search-step-dev.json.
set -euo pipefail
cd "$(dirname "$0")/../../../.."
P=${PLACER:-target/release/placer}
D=docs/runs/v2-admission/classifiers
RUN=runs/wv1-v2-admission
model() {
    local m=runs/clsfix/adm-$1
    rm -rf "$m" && mkdir -p "$m"
    for f in categories.json config.json templates.json sizes.json; do cp "$RUN/$f" "$m/"; done
    cp -r "$RUN/generator" "$m/" && cp -r "$2" "$m/classifier"
    "$P" search-step --model "$m" --pairs ../shared/data/world-v1/pairs/dev --steps 8 --json > "$D/$1.json"
}
model s1 runs/wv1-v2-held-all-s1/classifier
model s2 runs/judges-offline/cls-seed2/classifier
model j2 runs/wv1-v2-judges-s1/judges/2
python3 tools/search_step_sweep.py --out $D --table-only --names s1 s2 j2
