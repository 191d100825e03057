#!/bin/bash
# Larger generator batches with the learning rate scaled linearly, at
# iteration 0 (`placer train`: the generator on the naive programs, plus the
# classifier), seeds 0 and 1, each generator then scored on dev. The batch-64
# runs repeat the judge's iteration 0 (runs/it0-base) for a like-for-like time.
set -e
cd "$(dirname "$0")/../../.."
P=${P:-./target/release/placer}
OUT=docs/runs/batch-128
for v in b64-seed0:64:0.001:0 b64-seed1:64:0.001:1 b128-seed0:128:0.002:0 b128-seed1:128:0.002:1; do
  IFS=: read name batch lr seed <<< "$v"
  python3 - "$batch" "$lr" "$seed" > $OUT/$name.config.json <<'PY'
import json, sys
c = json.load(open("docs/runs/judge-iteration-0/config.json"))
c["generator_batch"], c["learning_rate"], c["seed"] = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
print(json.dumps(c, indent=1))
PY
  rm -rf runs/it0-$name
  /usr/bin/time -f "%e s wall" -o $OUT/$name.wall.txt \
    $P train --data ../shared/data/world-v1 --config $OUT/$name.config.json --seed $seed --out runs/it0-$name > $OUT/$name.log 2>&1
  cp runs/it0-$name/metrics.jsonl $OUT/$name.metrics.jsonl
done
for name in b64-seed0 b64-seed1 b128-seed0 b128-seed1; do
  $P eval --model runs/it0-$name --pairs ../shared/data/world-v1/pairs/dev --json > $OUT/$name.dev.json
done
