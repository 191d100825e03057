#!/bin/bash
# The offline choice of search.template_admission (docs/results.md,
# "Counted templates admitting what the classifier turns down"): the v2
# held, every-pair run's models (runs/wv1-v2-held-all, seed 0; and
# runs/wv1-v2-held-all-s1), 8 search steps on dev, with band substitutions
# (docs/runs/v2-held-all/sweep/bands4.config.json) and the admission share.
set -euo pipefail
cd "$(dirname "$0")/../../../.."
P=${PLACER:-target/release/placer}
D=docs/runs/v2-admission/offline
DEV=../shared/data/world-v1/pairs/dev
BANDS=docs/runs/v2-held-all/sweep/bands4.config.json
step() { "$P" search-step --model "$1" --config "$D/$2.config.json" --pairs $DEV --steps 8 --json > "$D/$2.json"; }
for a in 0.2 0.3 0.5; do
    jq ".search.template_admission=$a" $BANDS > $D/admission-$a.config.json
    step runs/wv1-v2-held-all admission-$a
done
jq '.search.template_admission=0.3' runs/wv1-v2-held-all/config.json > $D/admission-0.3-no-bands.config.json
step runs/wv1-v2-held-all admission-0.3-no-bands
jq '.search.template_admission=0.3 | .seed=1' $BANDS > $D/admission-0.3-seed1.config.json
step runs/wv1-v2-held-all-s1 admission-0.3-seed1
# Without admission: base.json is docs/runs/judges-offline/seed0.json (the
# seed-0 run's models, its own config), base-seed1.json the seed-1 run's
# docs/runs/v2-held-all/seed1/search-step-dev.json.
cp docs/runs/judges-offline/seed0.json $D/base.json
cp docs/runs/v2-held-all/seed1/search-step-dev.json $D/base-seed1.json
python3 tools/search_step_sweep.py --out $D --table-only --names base admission-0.3-no-bands admission-0.2 \
    admission-0.3 admission-0.5 base-seed1 admission-0.3-seed1
