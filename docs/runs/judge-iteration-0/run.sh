#!/bin/bash
# The offline judge from the loop's starting point: the iteration-0 generator
# (placer train = iteration 0 of the base run, same config and seed) beside
# each run's classifier (trained once, at iteration 0), 8 search steps on dev.
set -e
cd "$(dirname "$0")/../../.."
P=./target/release/placer
DEV=../shared/data/world-v1/pairs/dev
rm -rf runs/it0-base
$P train --data ../shared/data/world-v1 --config docs/runs/judge-iteration-0/config.json --out runs/it0-base 
for v in base hp; do
  rm -rf runs/judge-$v; mkdir -p runs/judge-$v
  cp -r runs/it0-base/generator runs/it0-base/categories.json runs/judge-$v/
  cp runs/it0-base/config.json runs/judge-$v/config.json
done
# runs/wv1-base and runs/wv1-hp: the full runs of docs/runs/world-v1-probe and world-v1-hard-prefix
cp -r runs/wv1-base/classifier runs/judge-base/classifier
cp -r runs/wv1-hp/classifier runs/judge-hp/classifier
for v in base hp; do
  $P search-step --model runs/judge-$v --config docs/runs/judge-iteration-0/config.json --pairs $DEV --steps 8 --json > docs/runs/judge-iteration-0/$v.json 
done
echo done

# Classifier variants trained alone (`--epochs 1` shortens only the
# generator, which is not used), each judged the same way.
for v in hard0.3-prefix prefix; do
  rm -rf runs/cls-$v runs/judge-$v
  $P train --data ../shared/data/world-v1 --config docs/runs/judge-iteration-0/$v.config.json --epochs 1 --out runs/cls-$v
  mkdir -p runs/judge-$v
  cp -r runs/it0-base/generator runs/it0-base/categories.json runs/judge-$v/
  cp runs/it0-base/config.json runs/judge-$v/config.json
  cp -r runs/cls-$v/classifier runs/judge-$v/classifier
  $P search-step --model runs/judge-$v --config docs/runs/judge-iteration-0/config.json --pairs $DEV --steps 8 --json > docs/runs/judge-iteration-0/$v.json
done

# This session's variants (variant.sh trains a classifier, rule.sh changes only the search).
SEED=1 docs/runs/judge-iteration-0/variant.sh base-seed1 'c["seed"] = 1'
docs/runs/judge-iteration-0/variant.sh hard0.3 'c["classifier_data"]["hard_negatives"] = 0.3'
SEED=1 docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-seed1 'c["seed"] = 1; c["classifier_data"].update(hard_negatives=0.3, prefix_context=True)'
docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-later1 'c["classifier_data"].update(hard_negatives=0.3, prefix_context=True, later_context=1.0)'
docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-later0.5 'c["classifier_data"].update(hard_negatives=0.3, prefix_context=True, later_context=0.5)'
docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-spare 'c["classifier_data"].update(hard_negatives=0.3, prefix_context=True, spare_siblings=True)'
SEED=1 docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-spare-seed1 'c["seed"] = 1; c["classifier_data"].update(hard_negatives=0.3, prefix_context=True, spare_siblings=True)'
docs/runs/judge-iteration-0/rule.sh base-rel-0.02 runs/judge-base 'c["search"]["score_relative_margin"] = -0.02'
docs/runs/judge-iteration-0/rule.sh base-rel-0 runs/judge-base 'c["search"]["score_relative_margin"] = 0.0'
docs/runs/judge-iteration-0/rule.sh base-seed1-rel-0.02 runs/judge-base-seed1 'c["search"]["score_relative_margin"] = -0.02'
# Thresholds from the classifier's own quantile (threshold_quantile).
for m in base base-seed1 hard0.3-prefix-spare hard0.3-prefix-spare-seed1; do
  for q in 0.2 0.1 0.05; do
    docs/runs/judge-iteration-0/rule.sh $m-q$q runs/judge-$m "c[\"search\"][\"threshold_quantile\"] = $q"
  done
done
# The classifier of the full run docs/runs/world-v1-spare-relu (runs/wv1-spare) beside the same generator.
rm -rf runs/judge-wv1-spare; mkdir -p runs/judge-wv1-spare
cp -r runs/it0-base/generator runs/it0-base/categories.json runs/it0-base/config.json runs/wv1-spare/classifier runs/judge-wv1-spare/
docs/runs/judge-iteration-0/rule.sh wv1-spare-relu runs/judge-wv1-spare 'pass'
for q in 0.2 0.1; do
  docs/runs/judge-iteration-0/rule.sh wv1-spare-relu-q$q runs/judge-wv1-spare "c[\"search\"][\"threshold_quantile\"] = $q"
done
# Two modes per orientation on top (both sides of a bed in one program).
for m in hard0.3-prefix-spare hard0.3-prefix-spare-seed1; do
  docs/runs/judge-iteration-0/rule.sh $m-q0.1-modes2 runs/judge-$m 'c["search"].update(threshold_quantile=0.1, modes_per_orientation=2)'
done
# Substitutions (another wall, another object of the category, the other side), all three or some.
m=hard0.3-prefix-spare
R=docs/runs/judge-iteration-0/rule.sh
for n in 2 4; do
  $R $m-q0.1-subs$n runs/judge-$m "c['search'].update(threshold_quantile=0.1, substitutions=$n)"
  $R $m-q0.1-modes2-subs$n runs/judge-$m "c['search'].update(threshold_quantile=0.1, modes_per_orientation=2, substitutions=$n)"
done
$R $m-q0.1-subs4-walls runs/judge-$m "c['search'].update(threshold_quantile=0.1, substitutions=4, substitute=dict(walls=True, objects=False, sides=False))"
$R $m-q0.1-subs4-objsides runs/judge-$m "c['search'].update(threshold_quantile=0.1, substitutions=4, substitute=dict(walls=False, objects=True, sides=True))"
# Substitutions asked to look more real than a relaxation: their own quantile.
for sq in 0.3 0.5; do
  $R $m-q0.1-subs4-sq$sq runs/judge-$m "c['search'].update(threshold_quantile=0.1, substitutions=4, substituted_quantile=$sq)"
done
# The cell audit (search-step's `classifier` field) of the recipe's two classifiers, under the shipped rule.
for m in hard0.3-prefix-spare hard0.3-prefix-spare-seed1; do
  $R $m-q0.1-modes2 runs/judge-$m 'c["search"]["modes_per_orientation"] = 2; c["search"]["threshold_quantile"] = 0.1'
done
# Classifier variants under the shipped rule (classifier.sh: the recipe's classifier data, a statement on top).
C=docs/runs/judge-iteration-0/classifier.sh
$C hard0.3-prefix-spare-sub0.3 'd["substituted_negatives"] = 0.3'
$C hard0.6-prefix-spare 'd["hard_negatives"] = 0.6'
RASTER='c["classifier"]["raster"] = {"grid": {"cells": 48, "resolution": 0.125}, "category_dim": 8, "width": 16, "out": 128}'
$C hard0.3-prefix-spare-raster "$RASTER"
SEED=1 ./docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-spare-raster-seed1 "d = c['classifier_data']; d.update(hard_negatives=0.3, prefix_context=True, spare_siblings=True); $RASTER"
# Their thresholds, and one quantile per category (quantile_per_category).
for q in 0.03 0.05; do
  $R hard0.6-prefix-spare-q$q-modes2 runs/judge-hard0.6-prefix-spare "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = $q"
done
for q in 0.02 0.05 0.07; do
  $R hard0.3-prefix-spare-raster-q$q-modes2 runs/judge-hard0.3-prefix-spare-raster "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = $q"
done
$R hard0.3-prefix-spare-raster-seed1-q0.05-modes2 runs/judge-hard0.3-prefix-spare-raster-seed1 "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = 0.05"
for m in hard0.3-prefix-spare hard0.6-prefix-spare; do
  for k in 5 10; do
    $R $m-q0.1-modes2-percat$k runs/judge-$m "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = 0.1; c['search']['quantile_per_category'] = $k"
  done
done
for q in 0.02 0.05; do
  $R hard0.3-prefix-spare-q$q-modes2-percat5 runs/judge-hard0.3-prefix-spare "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = $q; c['search']['quantile_per_category'] = 5"
done
$R hard0.3-prefix-spare-raster-q0.05-modes2-percat5 runs/judge-hard0.3-prefix-spare-raster "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = 0.05; c['search']['quantile_per_category'] = 5"
# A coarser raster: the same 6 m in 32 cells a side.
RASTER32='c["classifier"]["raster"] = {"grid": {"cells": 32, "resolution": 0.1875}, "category_dim": 8, "width": 16, "out": 128}'
./docs/runs/judge-iteration-0/variant.sh hard0.3-prefix-spare-raster32 "d = c['classifier_data']; d.update(hard_negatives=0.3, prefix_context=True, spare_siblings=True); $RASTER32"
$R hard0.3-prefix-spare-raster32-q0.05-modes2 runs/judge-hard0.3-prefix-spare-raster32 "c['search']['modes_per_orientation'] = 2; c['search']['threshold_quantile'] = 0.05"
