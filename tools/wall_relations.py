#!/usr/bin/env python3
"""How each category stands against the walls in a set of rooms: per
category the share of pieces with their back to a wall, their front to
one, only a side to one, standing free (no face within --gap of a wall),
or turned off the axes. Walls are the floor polygon's edges (any
rectilinear outline); a face touches a wall when it lies within --gap of
it and overlaps it along its length. What a category does in the training
rooms is what self-training can learn of it.

    python3 tools/wall_relations.py ../shared/data/world-v1/scenes/train.jsonl [--categories desk,tv_stand]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

RELATIONS = ("back", "side", "front", "free", "off-axis")
# The side a heading's front faces: 0 north (+y), 90 east (+x), ...
FRONT = {0: "N", 90: "E", 180: "S", 270: "W"}
OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}


def walls(floor: list[list[float]]) -> list[tuple[str, float, float, float]]:
    """Each axis-aligned edge as (side of the room it bounds, coordinate,
    lo, hi along it); the floor is counter-clockwise, so the room lies to
    the left of each edge."""
    out = []
    for (x0, y0), (x1, y1) in zip(floor, floor[1:] + floor[:1]):
        if abs(y0 - y1) < 1e-9 and x0 != x1:
            # Eastward edge: room above it, a south wall; westward: north.
            out.append(("S" if x1 > x0 else "N", y0, min(x0, x1), max(x0, x1)))
        elif abs(x0 - x1) < 1e-9 and y0 != y1:
            # Northward edge: room to its left, an east wall; southward: west.
            out.append(("E" if y1 > y0 else "W", x0, min(y0, y1), max(y0, y1)))
    return out


def touching(piece: dict, edges, gap: float) -> set[str]:
    """The sides of the room (N, E, S, W) whose walls a face of the piece touches."""
    w, d = piece["size"]
    h = round(piece["heading"]) % 360
    if h in (90, 270):
        w, d = d, w
    x, y = piece["position"]
    box = {"W": x - w / 2, "E": x + w / 2, "S": y - d / 2, "N": y + d / 2}
    out = set()
    for side, c, lo, hi in edges:
        if side in ("N", "S"):
            overlap = min(hi, box["E"]) - max(lo, box["W"])
        else:
            overlap = min(hi, box["N"]) - max(lo, box["S"])
        if overlap > 0 and abs(box[side] - c) <= gap:
            out.add(side)
    return out


def relation(piece: dict, edges, gap: float) -> str:
    h = round(piece["heading"]) % 360
    if h not in FRONT:
        return "off-axis"
    near = touching(piece, edges, gap)
    front = FRONT[h]
    if OPPOSITE[front] in near:
        return "back"
    if front in near:
        return "front"
    return "side" if near else "free"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", help="JSON-lines file of placer-scene/1 rooms")
    ap.add_argument("--categories", help="only these (comma-separated)")
    ap.add_argument("--gap", type=float, default=0.15, help="metres a face may stand off a wall and touch it")
    args = ap.parse_args()
    only = set(args.categories.split(",")) if args.categories else None
    counts: dict[str, Counter] = {}
    for n, line in enumerate(Path(args.scenes).read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            scene = json.loads(line)
        except json.JSONDecodeError as e:
            sys.exit(f"{args.scenes}:{n}: {e}")
        edges = walls(scene["floor"])
        for o in scene["objects"]:
            if o["category"] == "door" or (only is not None and o["category"] not in only):
                continue
            counts.setdefault(o["category"], Counter())[relation(o, edges, args.gap)] += 1
    if not counts:
        sys.exit(f"{args.scenes}: no piece of {args.categories or 'any category'}")
    print(f"{'category':<20} {'pieces':>6}  " + "  ".join(f"{r:>8}" for r in RELATIONS))
    for cat in sorted(counts):
        c = counts[cat]
        total = sum(c.values())
        print(f"{cat:<20} {total:>6}  " + "  ".join(f"{c[r] / total:>8.2f}" for r in RELATIONS))


if __name__ == "__main__":
    main()
