#!/bin/bash
# One classifier variant on the offline judge: the judge's config with the
# Python statement $2 applied to it (as `c`), a classifier trained alone
# (`--epochs 1` shortens only the generator, which is not used; SEED=N sets
# the run's seed), set beside the iteration-0 generator of runs/it0-base
# (run.sh), then 8 search steps on dev.
#   docs/runs/judge-iteration-0/variant.sh NAME 'c["classifier_data"]["hard_negatives"] = 0.3'
set -e
cd "$(dirname "$0")/../../.."
P=${P:-./target/release/placer}
V=$1
OUT=docs/runs/judge-iteration-0
$OUT/config.sh $V "$2"
rm -rf runs/cls-$V runs/judge-$V
$P train --data ../shared/data/world-v1 --config $OUT/$V.config.json --epochs 1 ${SEED:+--seed $SEED} --out runs/cls-$V > runs/cls-$V.log 2>&1
cp runs/cls-$V/metrics.jsonl $OUT/$V.train-metrics.jsonl
mkdir -p runs/judge-$V
cp -r runs/it0-base/generator runs/it0-base/categories.json runs/judge-$V/
cp runs/it0-base/config.json runs/judge-$V/config.json
cp -r runs/cls-$V/classifier runs/judge-$V/classifier
$P search-step --model runs/judge-$V --config $OUT/config.json --pairs ../shared/data/world-v1/pairs/dev --steps 8 --json > $OUT/$V.json
