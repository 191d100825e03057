#!/usr/bin/env python3
"""Whether pieces stand with what they belong to, in a set of rooms: a
nightstand beside a bed, a TV stand facing a seat (sofa, bed or
armchair), a corner side table beside a sofa or an armchair, a coffee
table in front of a sofa, a dining chair at a dining table. Per relation
the pieces of its category and the share that keep it. Boxes are the
pieces' axis-snapped footprints; "beside" is a gap of at most --gap
(0.3 m for chairs at tables) with an overlap along the touching side,
"facing" a ray from the piece's front centre that meets the other's box
within 8 m. Real rooms and rooms `placer synthesize` furnished on the same
floors compare what synthesis inherits from the placement model.

    python3 tools/piece_relations.py ../shared/data/world-v1/scenes/val.jsonl synthesized.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

BEDS = {"double_bed", "single_bed"}
SOFAS = {"multi_seat_sofa", "loveseat_sofa", "l_shaped_sofa"}


def box(o: dict) -> tuple[float, float, float, float]:
    w, d = o["size"]
    k = round(o["heading"] / 90) % 4
    ax, ay = (w / 2, d / 2) if k % 2 == 0 else (d / 2, w / 2)
    x, y = o["position"]
    return (x - ax, x + ax, y - ay, y + ay)


def beside(a, b, gap: float) -> bool:
    ox = min(a[1], b[1]) - max(a[0], b[0])
    oy = min(a[3], b[3]) - max(a[2], b[2])
    gx = max(a[0] - b[1], b[0] - a[1])
    gy = max(a[2] - b[3], b[2] - a[3])
    return (gx <= gap and oy > 0.05) or (gy <= gap and ox > 0.05)


def faces(o: dict, b) -> bool:
    h = math.radians(o["heading"])  # heading 0 faces +y, 90 faces +x
    dx, dy = math.sin(h), math.cos(h)
    x, y = o["position"]
    return any(b[0] <= x + dx * t <= b[1] and b[2] <= y + dy * t <= b[3] for t in (i * 0.1 for i in range(1, 81)))


def relations(gap: float):
    """(name, category, does the piece keep it among the room's others)."""
    def of(objs, cats):
        return [p for p in objs if p["category"] in cats]
    return [
        ("nightstand beside a bed", "nightstand", lambda o, objs: any(beside(box(o), box(p), gap) for p in of(objs, BEDS))),
        ("TV stand facing a seat", "tv_stand", lambda o, objs: any(faces(o, box(p)) for p in of(objs, SOFAS | BEDS | {"armchair"}))),
        ("corner side table beside a sofa or armchair", "corner_side_table",
         lambda o, objs: any(beside(box(o), box(p), gap) for p in of(objs, SOFAS | {"armchair"}))),
        ("coffee table in front of a sofa", "coffee_table", lambda o, objs: any(faces(p, box(o)) for p in of(objs, SOFAS))),
        ("dining chair at a dining table", "dining_chair",
         lambda o, objs: any(beside(box(o), box(p), 2 * gap) for p in of(objs, {"dining_table"}))),
    ]


def shares(path: Path, gap: float) -> dict[str, tuple[int, float]]:
    kept: dict[str, list[bool]] = {}
    rels = relations(gap)
    for line in path.read_text().splitlines():
        objs = json.loads(line)["objects"]
        for name, cat, keeps in rels:
            for o in (p for p in objs if p["category"] == cat):
                kept.setdefault(name, []).append(keeps(o, [p for p in objs if p is not o]))
    return {n: (len(v), sum(v) / len(v)) for n, v in kept.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rooms", nargs="+", help="JSON-lines files of placer-scene/1 rooms")
    ap.add_argument("--gap", type=float, default=0.15, help="metres between pieces that stand beside each other")
    args = ap.parse_args()
    per = [shares(Path(f), args.gap) for f in args.rooms]
    names = [n for n, _, _ in relations(args.gap)]
    print(f"{'relation':<45}" + "".join(f" {Path(f).name[:22]:>24}" for f in args.rooms))
    for n in names:
        cells = [f"{s[n][1]:.2f} of {s[n][0]}" if n in s else "-" for s in per]
        print(f"{n:<45}" + "".join(f" {c:>24}" for c in cells))


if __name__ == "__main__":
    main()
