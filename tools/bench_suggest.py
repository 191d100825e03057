#!/usr/bin/env python3
"""Wall time of `placer suggest` per call, as a user runs it: a fresh
process each time, so the model load counts. Without and with `--search`, over
the fixture scenes and a few objects each; prints the median and the 90th
percentile in milliseconds (JSON with --json). `--objects` keeps the cases
of those objects only.

    python3 tools/bench_suggest.py [--placer target/release/placer] [--model DIR] [--repeats 5] [--objects desk,...]
"""

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CASES = [
    ("rect-bedroom.json", ["nightstand", "wardrobe", "desk"]),
    ("clockwise-dining.json", ["dining_chair", "wine_cabinet"]),
    ("l-shaped-living.json", ["multi_seat_sofa", "coffee_table", "tv_stand"]),
    ("off-axis-library.json", ["bookshelf", "armchair"]),
]


def one_call(placer, scene, obj, extra):
    cmd = [placer, "suggest", str(REPO / "fixtures/scenes" / scene), "--object", obj, *extra]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: {p.stderr.strip()}")
    return dt * 1000.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    ap.add_argument("--model")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--objects", help="only these objects' cases (comma-separated)")
    a = ap.parse_args()
    model = ["--model", a.model] if a.model else []
    keep = set(a.objects.split(",")) if a.objects else None
    cases = [(s, [o for o in objs if keep is None or o in keep]) for s, objs in CASES]
    cases = [(s, objs) for s, objs in cases if objs]
    if not cases:
        raise SystemExit(f"--objects {a.objects}: no case has these objects")
    out = {}
    for name, flags in [("greedy", []), ("search", ["--search"])]:
        # One warm-up call so the binary is in the page cache for both.
        one_call(a.placer, cases[0][0], cases[0][1][0], model + flags)
        times = [
            one_call(a.placer, scene, obj, model + flags)
            for _ in range(a.repeats)
            for scene, objs in cases
            for obj in objs
        ]
        times.sort()
        out[name] = {
            "calls": len(times),
            "median_ms": round(statistics.median(times), 1),
            "p90_ms": round(times[int(0.9 * (len(times) - 1))], 1),
        }
    if a.json:
        print(json.dumps(out))
    else:
        for name, r in out.items():
            print(f"{name:<10} {r['calls']} calls  median {r['median_ms']} ms  p90 {r['p90_ms']} ms")


if __name__ == "__main__":
    main()
