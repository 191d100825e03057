#!/bin/bash
# One classifier variant judged under the shipped recipe's search (two modes
# per orientation, threshold at quantile 0.1): the shipped recipe's
# classifier data with the Python statement $2 applied to it (as `d`), a
# classifier trained alone by variant.sh, then 8 search steps on dev in
# NAME-q0.1-modes2.json, whose steps carry the cell audit (`classifier`).
#   docs/runs/judge-iteration-0/classifier.sh hard0.3-prefix-spare-sub0.3 'd["substituted_negatives"] = 0.3'
set -e
cd "$(dirname "$0")"
V=$1
RECIPE='d = c["classifier_data"]; d.update(hard_negatives=0.3, prefix_context=True, spare_siblings=True)'
./variant.sh $V "$RECIPE; $2"
./rule.sh $V-q0.1-modes2 runs/judge-$V 'c["search"]["modes_per_orientation"] = 2; c["search"]["threshold_quantile"] = 0.1'
