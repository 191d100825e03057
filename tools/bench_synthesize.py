#!/usr/bin/env python3
"""Wall time of `placer synthesize` for one room, as a user runs it: a fresh
process each time, so the model load counts (cold). Each fixture floor is
furnished afresh (`--clear-furniture`) with a new seed per repeat; prints
the median and the 90th percentile in milliseconds and the pieces placed
(JSON with --json). The warm figure, per room with the model loaded once,
is the time `synthesize` itself prints for a file of floors.

    python3 tools/bench_synthesize.py [--placer target/release/placer] [--model DIR] [--repeats 5]
"""

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FLOORS = ["rect-bedroom.json", "clockwise-dining.json", "l-shaped-living.json", "off-axis-library.json"]


def one_call(placer, floor, seed, model, out):
    cmd = [placer, "synthesize", str(REPO / "fixtures/scenes" / floor), "--clear-furniture",
           "--seed", str(seed), "--out", str(out), *(["--model", model] if model else [])]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: {p.stderr.strip()}")
    room = json.loads(out.read_text())
    return dt * 1000.0, sum(o["category"] != "door" for o in room["objects"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    ap.add_argument("--model")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    times, pieces = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "room.jsonl"
        for seed in range(a.repeats):
            for floor in FLOORS:
                t, n = one_call(a.placer, floor, seed, a.model, out)
                times.append(t)
                pieces.append(n)
    times.sort()
    result = {
        "calls": len(times),
        "median_ms": statistics.median(times),
        "p90_ms": times[int(0.9 * (len(times) - 1))],
        "mean_pieces": sum(pieces) / len(pieces),
    }
    if a.json:
        print(json.dumps(result))
    else:
        print(f"{result['calls']} rooms: median {result['median_ms']:.0f} ms, p90 {result['p90_ms']:.0f} ms, "
              f"{result['mean_pieces']:.1f} pieces a room")


if __name__ == "__main__":
    main()
