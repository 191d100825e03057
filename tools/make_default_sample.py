#!/usr/bin/env python3
"""Writes data/default/: the small world-v1 sample embedded in the binary.

Usage: python3 tools/make_default_sample.py WORLD_V1_DIR
Takes the first scenes of each room type in file order (train: 160 bedrooms,
100 living rooms, 80 dining rooms, 60 libraries; val: 20 of each) and the
first 10 val pairs of each room type by id. Plain copies, no re-encoding,
except that the category table gains the `tucks_under` relation of
docs/dsl.md (world-v1's table has none): chair-like categories under
table-like ones, as deep as the deepest tucked chair of shared/data/real-v1
(0.333 m, rounded up).
"""
import json, shutil, sys
from pathlib import Path

TRAIN = {"bedroom": 160, "livingroom": 100, "diningroom": 80, "library": 60}
VAL = {k: 20 for k in TRAIN}
PAIRS = 10
TUCK_DEPTH = 0.35
TUCKS = {
    "chair": ["desk", "dining_table", "dressing_table"],
    "dining_chair": ["desk", "dining_table"],
    "stool": ["desk", "dining_table", "dressing_table"],
}

def write_categories(src, dst):
    table = json.loads(src.read_text())
    for c in table["categories"]:
        if c["name"] in TUCKS:
            c["tucks_under"] = {u: TUCK_DEPTH for u in TUCKS[c["name"]]}
    dst.write_text(json.dumps(table, indent=1) + "\n")

def take(src, quota, dst):
    left = dict(quota)
    with open(src) as f, open(dst, "w") as out:
        for line in f:
            rt = json.loads(line)["room_type"]
            if left.get(rt, 0) > 0:
                left[rt] -= 1
                out.write(line if line.endswith("\n") else line + "\n")

def main():
    world = Path(sys.argv[1])
    out = Path(__file__).resolve().parent.parent / "data" / "default"
    (out / "scenes").mkdir(parents=True, exist_ok=True)
    write_categories(world / "categories.json", out / "categories.json")
    take(world / "scenes/train.jsonl", TRAIN, out / "scenes/train.jsonl")
    take(world / "scenes/val.jsonl", VAL, out / "scenes/val.jsonl")
    pairs = out / "pairs/val"
    if pairs.exists():
        shutil.rmtree(pairs)
    pairs.mkdir(parents=True)
    counts = {}
    for p in sorted((world / "pairs/val").glob("*.json")):
        rt = p.name.split("-")[0]
        if counts.get(rt, 0) < PAIRS:
            counts[rt] = counts.get(rt, 0) + 1
            shutil.copy(p, pairs / p.name)
            shutil.copy(p.with_suffix(".npy"), pairs / p.with_suffix(".npy").name)

if __name__ == "__main__":
    main()
