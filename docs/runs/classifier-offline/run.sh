#!/bin/bash
# Classifier variants on world-v1 (iteration-0 classifier, 1 generator epoch), each
# judged offline with the shipped generator: search-step on dev, 3 steps.
cd /tmp/cls
P=/tmp/placer-exp2
BASE=/work/main/models/default/config.json
DEV=/work/shared/data/world-v1/pairs/dev
for name in base hard prefix hard-prefix; do
  [ -f $name.search.json ] && continue
  python3 - "$name" <<'PY'
import json, sys
name = sys.argv[1]
c = json.load(open('/work/main/models/default/config.json'))
c['workers'] = 2
cd = c['classifier_data']
if 'hard' in name: cd['hard_negatives'] = 1.0
if 'prefix' in name: cd['prefix_context'] = True
json.dump(c, open(f'/tmp/cls/{name}.config.json', 'w'), indent=1)
PY
  s=$(date +%s)
  $P train --data /work/shared/data/world-v1 --config $name.config.json --epochs 1 --out /tmp/cls/$name > $name.log 2>&1 || { echo "fail train $name" >> status; continue; }
  rm -rf $name-model; cp -r /work/main/models/default $name-model; rm -rf $name-model/classifier; cp -r /tmp/cls/$name/classifier $name-model/classifier
  $P search-step --model $name-model --config $BASE --pairs $DEV --steps 3 --json > $name.search.json 2>>$name.log || echo "fail search $name" >> status
  echo "$name $(( $(date +%s) - s )) s" >> status
done
echo alldone >> status
