#!/bin/bash
# Writes NAME.config.json here: the judge's config.json with the Python
# statement $2 applied to it (as `c`). Used by variant.sh and rule.sh.
set -e
cd "$(dirname "$0")"
python3 - "$2" > $1.config.json <<'PY'
import json, sys
c = json.load(open("config.json"))
exec(sys.argv[1])
print(json.dumps(c, indent=1))
PY
