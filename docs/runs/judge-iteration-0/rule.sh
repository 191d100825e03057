#!/bin/bash
# One search-rule variant on the offline judge: the judge's config with the
# Python statement $3 applied to it (as `c`), 8 search steps on dev with the
# model folder $2 (a judge folder made by run.sh or variant.sh).
#   docs/runs/judge-iteration-0/rule.sh NAME runs/judge-base 'c["search"]["score_relative_margin"] = -0.02'
set -e
cd "$(dirname "$0")/../../.."
P=${P:-./target/release/placer}
V=$1
OUT=docs/runs/judge-iteration-0
$OUT/config.sh $V "$3"
$P search-step --model $2 --config $OUT/$V.config.json --pairs ../shared/data/world-v1/pairs/dev --steps 8 --json > $OUT/$V.json
