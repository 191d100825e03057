#!/usr/bin/env python3
"""The lines of a scenes file whose rooms a pairs folder was drawn from.

world-v1's scenes/val.jsonl holds the rooms of both pairs/dev and
pairs/val; leave-one-out on the dev rooms alone can be chosen on without
touching the rooms that are only reported:

    python3 tools/scenes_of_pairs.py ../shared/data/world-v1/pairs/dev \
        ../shared/data/world-v1/scenes/val.jsonl > dev-scenes.jsonl
"""
import json
import sys
from pathlib import Path


def main() -> int:
    if len(sys.argv) != 3:
        print("usage: scenes_of_pairs.py PAIRS_DIR SCENES.jsonl", file=sys.stderr)
        return 2
    pairs, scenes = Path(sys.argv[1]), Path(sys.argv[2])
    ids = {json.loads(p.read_text())["scene"]["id"] for p in sorted(pairs.glob("*.json"))}
    kept = 0
    with scenes.open() as f:
        for line in f:
            if line.strip() and json.loads(line)["id"] in ids:
                sys.stdout.write(line)
                kept += 1
    if kept != len(ids):
        print(f"{len(ids) - kept} of {len(ids)} rooms are not in {scenes}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
