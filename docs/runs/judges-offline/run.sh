#!/bin/bash
# The offline classifier study of docs/results.md ("Judges: several
# classifiers averaged"). Every classifier is set beside the generator of
# the v2 held, every-pair run (runs/wv1-v2-held-all, seed 0;
# docs/runs/v2-held-all/) and judged by 8 search steps on dev.
# NAME.config.json is the run config a classifier was trained with
# (`placer train`: its --epochs 1 only shortens the generator, not used),
# NAME.train-metrics.jsonl its iteration-0 record, NAME.json the
# search-step output.
set -euo pipefail
cd "$(dirname "$0")/../../.."
P=${PLACER:-target/release/placer}
D=docs/runs/judges-offline
RUN=runs/wv1-v2-held-all
DEV=../shared/data/world-v1/pairs/dev

# A model folder: the run's generator, templates and config, with the
# classifier in $2 and further judges in $3 ... (judges/1/, ...).
model() {
    local m=runs/judges-offline/$1 i=1
    rm -rf "$m" && mkdir -p "$m/judges"
    for f in categories.json config.json templates.json sizes.json; do cp "$RUN/$f" "$m/"; done
    cp -r "$RUN/generator" "$m/"
    cp -r "$2" "$m/classifier"
    shift 2
    for c in "$@"; do cp -r "$c" "$m/judges/$i"; i=$((i + 1)); done
}

# One classifier: NAME SEED JQ-FILTER (the change to the run's config).
classifier() {
    jq "$3" docs/runs/v2-held-all/config.json > "$D/$1.config.json"
    "$P" train --data ../shared/data/world-v1 --config "$D/$1.config.json" --seed "$2" --epochs 1 \
        --templates models/default/templates.json --out "runs/judges-offline/cls-$1"
    cp "runs/judges-offline/cls-$1/metrics.jsonl" "$D/$1.train-metrics.jsonl"
    model "$1" "runs/judges-offline/cls-$1/classifier"
    "$P" search-step --model "runs/judges-offline/$1" --pairs $DEV --steps 8 --json > "$D/$1.json"
}

classifier seed0 0 '.'
classifier seed2 2 '.'
classifier seed3 3 '.'
classifier samples12 0 '.classifier_data.samples_per_scene=12'
classifier epochs2 0 '.classifier_epochs=2'
classifier epochs3 0 '.classifier_epochs=3'
classifier epochs8 0 '.classifier_epochs=8'

# The seed-1 run's own classifier (runs/wv1-v2-held-all-s1) beside the
# seed-0 generator.
model seed1 runs/wv1-v2-held-all-s1/classifier
"$P" search-step --model runs/judges-offline/seed1 --pairs $DEV --steps 8 --json > $D/seed1.json

# The seed-1 run's generator (and config) beside the seed-0 run's classifier.
m=runs/judges-offline/generator-seed1
rm -rf $m && mkdir -p $m
S1=runs/wv1-v2-held-all-s1
for f in categories.json config.json templates.json sizes.json; do cp $S1/$f $m/; done
cp -r $S1/generator $m/ && cp -r $RUN/classifier $m/
"$P" search-step --model $m --pairs $DEV --steps 8 --json > $D/generator-seed1.json

# The seed-0 classifier scoring 32 placements per candidate, not 12.
jq '.search.score_samples=32' $RUN/config.json > $D/score32.config.json
"$P" search-step --model $RUN --config $D/score32.config.json --pairs $DEV --steps 8 --json > $D/score32.json

# Judges: classifiers of seeds 1-3 (and 0) averaged.
C=runs/judges-offline
model judges-23 $C/cls-seed2/classifier $C/cls-seed3/classifier
model judges-123 runs/wv1-v2-held-all-s1/classifier $C/cls-seed2/classifier $C/cls-seed3/classifier
model judges-0123 $RUN/classifier runs/wv1-v2-held-all-s1/classifier $C/cls-seed2/classifier $C/cls-seed3/classifier
for j in judges-23 judges-123 judges-0123; do
    "$P" search-step --model $C/$j --pairs $DEV --steps 8 --json > $D/$j.json
done

# The four averaged with band substitutions (the v2 run's sweep), 4 steps.
"$P" search-step --model $C/judges-0123 --config docs/runs/v2-held-all/sweep/bands4.config.json \
    --pairs $DEV --steps 4 --json > $D/judges-0123-bands4.json

python3 tools/search_step_sweep.py --out $D --table-only --names seed0 seed1 seed2 seed3 \
    samples12 epochs2 epochs3 epochs8 score32 judges-23 judges-123 judges-0123

# Proposals in an orientation the current program has no mode in, accepted
# at their own quantile (search.new_orientation_quantile), seed-0 models.
for q in 0.05 0.2 0.3; do
    jq ".search.new_orientation_quantile=$q" $RUN/config.json > $D/new-orientation-$q.config.json
    "$P" search-step --model $RUN --config $D/new-orientation-$q.config.json --pairs $DEV --steps 8 --json \
        > $D/new-orientation-$q.json
done
python3 tools/search_step_sweep.py --out $D --table-only --names seed0 new-orientation-0.05 \
    new-orientation-0.2 new-orientation-0.3

# The search's own seed (the run config's: generator samples and the
# placements drawn), seed-0 models; and with search.fixed_draws.
for s in 1 2; do
    jq ".seed=$s" $RUN/config.json > $D/search-seed$s.config.json
    "$P" search-step --model $RUN --config $D/search-seed$s.config.json --pairs $DEV --steps 8 --json > $D/search-seed$s.json
done
jq '.search.fixed_draws=true' $RUN/config.json > $D/fixed-draws.config.json
"$P" search-step --model $RUN --config $D/fixed-draws.config.json --pairs $DEV --steps 8 --json > $D/fixed-draws.json
for s in 1 2; do
    jq ".seed=$s | .search.fixed_draws=true" $RUN/config.json > $D/fixed-draws-seed$s.config.json
    "$P" search-step --model $RUN --config $D/fixed-draws-seed$s.config.json --pairs $DEV --steps 8 --json \
        > $D/fixed-draws-seed$s.json
done
python3 tools/search_step_sweep.py --out $D --table-only --names seed0 search-seed1 search-seed2 \
    fixed-draws fixed-draws-seed1 fixed-draws-seed2

# The judges of the seed-1 run with judges 2 (runs/wv1-v2-judges-s1,
# docs/runs/v2-judges/) beside the seed-0 generator: all three averaged,
# and each further judge alone (its classifier/ is the seed-1 run's).
J=runs/wv1-v2-judges-s1
model run-judges $J/classifier $J/judges/1 $J/judges/2
model run-judge-1 $J/judges/1
model run-judge-2 $J/judges/2
for j in run-judges run-judge-1 run-judge-2; do
    "$P" search-step --model $C/$j --pairs $DEV --steps 8 --json > $D/$j.json
done
python3 tools/search_step_sweep.py --out $D --table-only --names seed1 run-judge-1 run-judge-2 run-judges
