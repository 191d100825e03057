#!/usr/bin/env python3
"""What the search did to each pair's target: reads the file of
`placer search-step --programs OUT.jsonl` and prints, per query category,
the targets' mean F1 at step 0 and at the last step, then how the changed
programs changed (a mode or-ed beside the naive program, a leaf deleted, a
leaf replaced, or otherwise) and what that did to F1. With --category C it
prints each pair of C step by step instead, one line per program it held.

    placer search-step --model M --config C --pairs DEV --steps 8 --programs targets.jsonl
    python3 tools/target_changes.py targets.jsonl
    python3 tools/target_changes.py targets.jsonl --category tv_stand
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict

LEAF = re.compile(r"(attach|reachable_by_arm|align|face|centred|near|far)\(([^)]*)\)")


def leaves(program: str | None) -> set[tuple[str, str]]:
    return set(LEAF.findall(program or ""))


def kind(before: str, after: str) -> str:
    """How `after` came from `before` (both program texts)."""
    if after.startswith("or(") and before in after:
        return "mode added beside it"
    a, b = leaves(before), leaves(after)
    if b < a:
        return "leaf deleted"
    if a - b and b - a:
        return "leaf replaced"
    return "other"


def read(path: str) -> dict[str, dict[int, dict]]:
    """Per pair, its line at each step."""
    by_pair: dict[str, dict[int, dict]] = defaultdict(dict)
    with open(path) as f:
        for line in f:
            row = json.loads(line)
            by_pair[row["pair"]][row["step"]] = row
    return by_pair


def summary(by_pair: dict[str, dict[int, dict]], min_pairs: int) -> None:
    last = max(max(steps) for steps in by_pair.values())
    per_category: dict[str, list[tuple[float, float]]] = defaultdict(list)
    changes: dict[str, list[float]] = defaultdict(list)
    for steps in by_pair.values():
        first, end = steps[0], steps[last]
        f0, f1 = first["scores"]["f1"], end["scores"]["f1"]
        per_category[first["category"]].append((f0, f1))
        if first["program"] and end["program"] != first["program"]:
            changes[kind(first["program"], end["program"])].append(f1 - f0)
    print(f"category: mean target F1 at step 0 -> step {last} (categories of >= {min_pairs} pairs)")
    rows = sorted(per_category.items(), key=lambda kv: sum(b - a for a, b in kv[1]) / len(kv[1]))
    for category, fs in rows:
        if len(fs) >= min_pairs:
            n = len(fs)
            print(f"  {category:20s} {n:3d} pairs  {sum(a for a, _ in fs) / n:.3f} -> {sum(b for _, b in fs) / n:.3f}")
    print(f"changed programs (step 0 -> step {last}): pairs, of them worse / better, summed F1 change")
    for k, ds in sorted(changes.items()):
        worse = sum(d < -1e-9 for d in ds)
        better = sum(d > 1e-9 for d in ds)
        print(f"  {k:22s} {len(ds):3d}  {worse:3d} / {better:3d}  {sum(ds):+.2f}")
    print("each step's changes: pairs, of them worse / better, their F1 changes summed (lost / gained)")
    for step in range(1, last + 1):
        ds = [
            steps[step]["scores"]["f1"] - steps[step - 1]["scores"]["f1"]
            for steps in by_pair.values()
            if steps[step]["program"] != steps[step - 1]["program"]
        ]
        lost = sum(d for d in ds if d < 0)
        gained = sum(d for d in ds if d > 0)
        worse, better = sum(d < -1e-9 for d in ds), sum(d > 1e-9 for d in ds)
        print(f"  step {step}: {len(ds):3d}  {worse:3d} / {better:3d}  {lost:+.2f} / {gained:+.2f}")


def trajectories(by_pair: dict[str, dict[int, dict]], category: str) -> None:
    for pair, steps in sorted(by_pair.items()):
        if steps[0]["category"] != category:
            continue
        print(pair)
        held = object()
        for step in sorted(steps):
            row = steps[step]
            if row["program"] != held:
                s = row["scores"]
                print(f"  step {step}: P {s['precision']:.2f} R {s['recall']:.2f} F1 {s['f1']:.2f}  {row['program']}")
            held = row["program"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("programs", help="the --programs file of placer search-step")
    ap.add_argument("--category", help="print this category's pairs step by step")
    ap.add_argument("--min-pairs", type=int, default=8, help="smallest category listed (default 8)")
    args = ap.parse_args()
    by_pair = read(args.programs)
    if args.category:
        trajectories(by_pair, args.category)
    else:
        summary(by_pair, args.min_pairs)


if __name__ == "__main__":
    main()
