#!/bin/bash
# Modes taken only from a program's or-parts (docs/results.md, "A carried
# mode that was the whole room"): the v2 held, every-pair run's models of
# seeds 0 and 1, 8 search steps on dev, with and without band substitutions
# and template admission (docs/runs/v2-admission/offline/ holds the same
# searches before the fix).
set -euo pipefail
cd "$(dirname "$0")/../../.."
P=${PLACER:-target/release/placer}
D=docs/runs/or-modes
DEV=../shared/data/world-v1/pairs/dev
A=docs/runs/v2-admission/offline
step() { "$P" search-step --model "$1" --config "$2" --pairs $DEV --steps 8 --json > "$D/$3.json"; }
step runs/wv1-v2-held-all docs/runs/v2-held-all/config.json base
step runs/wv1-v2-held-all-s1 docs/runs/v2-held-all/seed1/config.json base-seed1
step runs/wv1-v2-held-all $A/admission-0.3.config.json admission-0.3
step runs/wv1-v2-held-all-s1 $A/admission-0.3-seed1.config.json admission-0.3-seed1
for f in base base-seed1 admission-0.3 admission-0.3-seed1; do cp $A/$f.json $D/before-$f.json; done
python3 tools/search_step_sweep.py --out $D --table-only --names before-base base before-base-seed1 base-seed1 \
    before-admission-0.3 admission-0.3 before-admission-0.3-seed1 admission-0.3-seed1
