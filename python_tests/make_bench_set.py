"""Writes the fixed benchmark set fixtures/bench/{scenes,programs}.jsonl.

    python python_tests/make_bench_set.py [--pairs DIR] [--categories FILE] [--out DIR]

Scenes: the first 5 val pairs per room type (sorted by id; 20 in all) with
their partial scene and query, plus one synthetic 6 m x 6 m room with a bed,
two nightstands and a wardrobe. Programs: 2,000 seeded random programs
(reference_executor.random_program, seed 20240), program i on scene i mod 21.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_executor as R  # noqa: E402
from _paths import BENCH_DIR, categories_path, val_pairs_dir  # noqa: E402

ROOM_TYPES = ("bedroom", "livingroom", "diningroom", "library")
PER_ROOM = 5
N_PROGRAMS = 2000
SEED = 20240

SYNTHETIC = {
    "id": "synthetic-6x6",
    "scene": {
        "format": "placer-scene/1",
        "id": "synthetic-6x6",
        "room_type": "bedroom",
        "floor": [[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0]],
        "objects": [
            {"category": "double_bed", "size": [1.8, 2.1], "position": [0.0, 1.95], "heading": 180.0},
            {"category": "nightstand", "size": [0.5, 0.42], "position": [-1.2, 2.79], "heading": 180.0},
            {"category": "nightstand", "size": [0.5, 0.42], "position": [1.2, 2.79], "heading": 180.0},
            {"category": "wardrobe", "size": [1.4, 0.6], "position": [-2.7, -1.0], "heading": 90.0},
        ],
    },
    "object": "desk",
    "size": [1.2, 0.6],
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=Path, default=val_pairs_dir())
    ap.add_argument("--categories", type=Path, default=categories_path())
    ap.add_argument("--out", type=Path, default=BENCH_DIR)
    a = ap.parse_args(argv)
    if a.pairs is None or not a.pairs.is_dir():
        ap.error("no val pairs directory (set PLACER_VAL_PAIRS or pass --pairs)")
    if a.categories is None or not a.categories.exists():
        ap.error("no categories.json (set PLACER_CATEGORIES or pass --categories)")
    cats = R.load_categories(a.categories)

    entries = []
    files = sorted(a.pairs.glob("*.json"))
    for rt in ROOM_TYPES:
        picked = [f for f in files if f.name.startswith(rt + "-")][:PER_ROOM]
        if len(picked) < PER_ROOM:
            ap.error(f"only {len(picked)} {rt} pairs in {a.pairs}")
        for f in picked:
            p = json.loads(f.read_text())
            entries.append({"id": p["id"], "scene": p["scene"], "object": p["query"]["category"],
                            "size": p["query"]["size"]})
    entries.append(SYNTHETIC)

    scenes = [R.load_scene(e["scene"], cats) for e in entries]
    rng = random.Random(SEED)
    programs = []
    for i in range(N_PROGRAMS):
        n = i % len(entries)
        tree = R.random_program(scenes[n], rng)
        R.check_program(tree, scenes[n])
        programs.append({"scene": entries[n]["id"], "program": R.print_program(tree)})

    a.out.mkdir(parents=True, exist_ok=True)
    with open(a.out / "scenes.jsonl", "w", encoding="utf-8") as f:
        for e in entries:
            f.write(json.dumps(e, separators=(",", ":")) + "\n")
    with open(a.out / "programs.jsonl", "w", encoding="utf-8") as f:
        for p in programs:
            f.write(json.dumps(p, separators=(",", ":")) + "\n")
    print(f"wrote {len(entries)} scenes and {len(programs)} programs to {a.out}")


if __name__ == "__main__":
    main()
