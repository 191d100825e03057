"""Times the NumPy reference executor on fixtures/bench/programs.jsonl.

    python python_tests/bench_reference.py --json

Single-threaded. For a fair comparison with the Rust bench, validity is
CACHED per (scene, query) -- computed once per scene before timing -- and
parsing is done before timing too: the time per program covers executing the
program tree plus the final AND with the cached validity mask, nothing else.
Prints one JSON line: {"programs", "programs_per_s", "p50_us", "p99_us"}.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_executor as R  # noqa: E402
from _paths import BENCH_DIR, categories_path  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bench", type=Path, default=BENCH_DIR)
    ap.add_argument("--categories", type=Path, default=categories_path())
    ap.add_argument("--json", action="store_true", help="print one JSON line (the only output format)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed passes over the set first")
    a = ap.parse_args(argv)
    if a.categories is None or not a.categories.exists():
        ap.error("no categories.json (set PLACER_CATEGORIES or pass --categories)")
    cats = R.load_categories(a.categories)

    ctx = {}
    for line in (a.bench / "scenes.jsonl").read_text().splitlines():
        e = json.loads(line)
        sc = R.load_scene(e["scene"], cats)
        grid = R.make_grid(sc)
        size = R.check_size(e["size"])
        ctx[e["id"]] = (sc, grid, size, R.validity(sc, size, grid))  # validity cached per (scene, query)
    jobs = []
    for line in (a.bench / "programs.jsonl").read_text().splitlines():
        p = json.loads(line)
        sc, grid, size, valid = ctx[p["scene"]]
        tree = R.parse_program(p["program"])
        R.check_program(tree, sc)
        jobs.append((tree, sc, size, grid, valid))

    for _ in range(a.warmup):
        for tree, sc, size, grid, valid in jobs:
            R.eval_program(tree, sc, size, grid) & valid
    times = np.empty(len(jobs), dtype=np.int64)
    clock = time.perf_counter_ns
    t_all = clock()
    for n, (tree, sc, size, grid, valid) in enumerate(jobs):
        t0 = clock()
        R.eval_program(tree, sc, size, grid) & valid
        times[n] = clock() - t0
    total_s = (clock() - t_all) / 1e9
    out = {
        "programs": len(jobs),
        "programs_per_s": round(len(jobs) / total_s, 1),
        "p50_us": round(float(np.percentile(times, 50)) / 1e3, 1),
        "p99_us": round(float(np.percentile(times, 99)) / 1e3, 1),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
