#!/bin/bash
# Classifier seeds after the or-parts fix (docs/results.md, "A carried mode
# that was the whole room"): each classifier of docs/runs/judges-offline/
# beside the seed-0 v2 run's generator, searched with template admission
# (docs/runs/v2-admission/offline/admission-0.3.config.json), 8 steps on
# dev. s0 is the run's own classifier (../admission-0.3.json), s1 the
# seed-1 run's, s2 / s3 those trained by docs/runs/judges-offline/run.sh
# (run it first; this session's figures used the same classifiers kept in
# runs/clsx/s2, s3 from the stop that trained them),
# j1 / j2 the judges run's further two (runs/wv1-v2-judges-s1/judges/).
set -euo pipefail
cd "$(dirname "$0")/../../../.."
P=${PLACER:-target/release/placer}
D=docs/runs/or-modes/classifiers
RUN=runs/wv1-v2-held-all
C=docs/runs/v2-admission/offline/admission-0.3.config.json
model() {
    local m=runs/clsfix/$1
    rm -rf "$m" && mkdir -p "$m"
    for f in categories.json config.json templates.json sizes.json; do cp "$RUN/$f" "$m/"; done
    cp -r "$RUN/generator" "$m/" && cp -r "$2" "$m/classifier"
    "$P" search-step --model "$m" --config $C --pairs ../shared/data/world-v1/pairs/dev --steps 8 --json > "$D/$1.json"
}
model s1 runs/wv1-v2-held-all-s1/classifier
model s2 runs/judges-offline/cls-seed2/classifier
model s3 runs/judges-offline/cls-seed3/classifier
model j1 runs/wv1-v2-judges-s1/judges/1
model j2 runs/wv1-v2-judges-s1/judges/2
cp docs/runs/or-modes/admission-0.3.json $D/s0.json
python3 tools/search_step_sweep.py --out $D --table-only --names s0 s1 s2 s3 j1 j2
