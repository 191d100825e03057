"""Times the NumPy reference executor on fixtures/bench/programs.jsonl.

    python python_tests/bench_reference.py --json

Single-threaded; prints one JSON line. The figures mirror those of the Rust
bench (crates/placer-dsl/src/bench.rs, `placer bench exec --json`) field for
field, so they compare like with like.

Untimed everywhere: reading the files, load_scene (floor, walls, snapped
boxes), make_grid, check_size, parsing and checking every program. (The
Rust cold timer does include its grid and snapped boxes, a small part of
its context build.)

Memoised executor (the careful NumPy user): per (scene, query) the validity
mask and each distinct leaf's mask (a dict keyed by the leaf tuple) are
computed once and reused; a program is its tree of `&` / `|` over the
memoised leaves, then `& validity`.

- cold_* : one pass over every program once, in file order, timed as a
  whole, every memo empty at the start: validity is computed when a scene's
  first program runs, each leaf when a program first needs it, and every
  program's mask (program & validity) is built. cold_programs_per_s is the
  programs over the wall time of the median of --cold-passes passes, each
  with fresh memos; cold_first_programs_per_s is the very first pass.
- context_p50_us : the median time of one validity computation over all
  cold passes (the part of the Rust context build NumPy has).
- warm_* : the memos of the last cold pass (validity and every leaf the set
  uses already computed), --repeats passes each timed per program around the
  evaluation and the final `& validity` alone (counting outside the timer).
  warm_programs_per_s is runs over the sum of those times; warm_p50_us and
  warm_p99_us are nearest-rank percentiles of them, as on the Rust side.
- checksum_cells : the set cells of all masks of one warm pass, counted
  (np.count_nonzero) outside every timer; must equal the Rust bench's.

Unmemoised executor (unmemoised_*; the figure this script reported before):
validity computed once per scene before timing, but every leaf recomputed
for every program (eval_program). --warmup untimed passes, then one pass
timed per program around `eval_program(...) & validity`; programs/s is runs
over the sum of those times, percentiles as above.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_executor as R  # noqa: E402
from _paths import BENCH_DIR, categories_path  # noqa: E402

clock = time.perf_counter_ns


def percentile(sorted_values, p):
    """Nearest rank: sorted[round((n - 1) * p)], rounding halves up (as Rust's f64::round)."""
    return sorted_values[math.floor((len(sorted_values) - 1) * p + 0.5)]


def eval_memo(tree, sc, size, grid, leaves):
    """eval_program with each leaf's mask looked up in (or added to) `leaves`."""
    op = tree[0]
    if op == "and":
        return eval_memo(tree[1], sc, size, grid, leaves) & eval_memo(tree[2], sc, size, grid, leaves)
    if op == "or":
        return eval_memo(tree[1], sc, size, grid, leaves) | eval_memo(tree[2], sc, size, grid, leaves)
    m = leaves.get(tree)
    if m is None:
        m = leaves[tree] = R.eval_program(tree, sc, size, grid)
    return m


def cold_pass(scenes, jobs, validity_us):
    """Every program once from empty memos -> (seconds, memos)."""
    memos = [None] * len(scenes)
    t_all = clock()
    for si, tree in jobs:
        sc, grid, size, cat = scenes[si]
        memo = memos[si]
        if memo is None:
            t0 = clock()
            memo = memos[si] = (R.validity(sc, size, grid, category=cat), {})
            validity_us.append((clock() - t0) / 1e3)
        eval_memo(tree, sc, size, grid, memo[1]) & memo[0]
    return (clock() - t_all) / 1e9, memos


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bench", type=Path, default=BENCH_DIR)
    ap.add_argument("--categories", type=Path, default=categories_path())
    ap.add_argument("--json", action="store_true", help="print one JSON line (the only output format)")
    ap.add_argument("--cold-passes", type=int, default=5, help="fresh-memo passes behind the cold figure")
    ap.add_argument("--repeats", type=int, default=5, help="timed warm passes of the memoised executor")
    ap.add_argument("--warmup", type=int, default=1, help="untimed unmemoised passes before its timed one")
    a = ap.parse_args(argv)
    if a.categories is None or not a.categories.exists():
        ap.error("no categories.json (set PLACER_CATEGORIES or pass --categories)")
    cats = R.load_categories(a.categories)

    scenes, index = [], {}
    for line in (a.bench / "scenes.jsonl").read_text().splitlines():
        if not line.strip():
            continue
        e = json.loads(line)
        sc = R.load_scene(e["scene"], cats)
        index[e["id"]] = len(scenes)
        scenes.append((sc, R.make_grid(sc), R.check_size(e["size"]), e["object"]))
    jobs = []
    for line in (a.bench / "programs.jsonl").read_text().splitlines():
        if not line.strip():
            continue
        p = json.loads(line)
        si = index[p["scene"]]
        tree = R.parse_program(p["program"])
        R.check_program(tree, scenes[si][0])
        jobs.append((si, tree))
    n = len(jobs)

    # Memoised: cold passes, each from empty memos.
    cold_passes = max(1, a.cold_passes)
    pass_s, validity_us = [], []
    for _ in range(cold_passes):
        seconds, memos = cold_pass(scenes, jobs, validity_us)
        pass_s.append(seconds)
    first_s = pass_s[0]
    pass_s.sort()
    validity_us.sort()
    cold_s = percentile(pass_s, 0.5)

    # Memoised, warm: the last cold pass's memos.
    repeats = max(1, a.repeats)
    warm = np.empty(n * repeats, dtype=np.int64)
    for r in range(repeats):
        checksum = 0
        for j, (si, tree) in enumerate(jobs):
            sc, grid, size, cat = scenes[si]
            valid, leaves = memos[si]
            t0 = clock()
            m = eval_memo(tree, sc, size, grid, leaves) & valid
            warm[r * n + j] = clock() - t0
            checksum += int(np.count_nonzero(m))
    warm_us = np.sort(warm) / 1e3

    # Unmemoised: validity cached before timing, leaves recomputed per program.
    valid = [R.validity(sc, size, grid, category=cat) for sc, grid, size, cat in scenes]
    for _ in range(a.warmup):
        for si, tree in jobs:
            sc, grid, size, cat = scenes[si]
            R.eval_program(tree, sc, size, grid) & valid[si]
    plain = np.empty(n, dtype=np.int64)
    for j, (si, tree) in enumerate(jobs):
        sc, grid, size, cat = scenes[si]
        t0 = clock()
        R.eval_program(tree, sc, size, grid) & valid[si]
        plain[j] = clock() - t0
    plain_us = np.sort(plain) / 1e3

    out = {
        "scenes": len(scenes),
        "programs": n,
        "cold_passes": cold_passes,
        "cold_programs_per_s": round(n / cold_s, 1),
        "cold_first_programs_per_s": round(n / first_s, 1),
        "cold_seconds": round(cold_s, 4),
        "context_p50_us": round(float(percentile(validity_us, 0.5)), 1),
        "warm_runs": int(warm.size),
        "warm_programs_per_s": round(warm.size / (warm.sum() / 1e9), 1),
        "warm_p50_us": round(float(percentile(warm_us, 0.5)), 2),
        "warm_p99_us": round(float(percentile(warm_us, 0.99)), 2),
        "checksum_cells": checksum,
        "unmemoised_programs_per_s": round(n / (plain.sum() / 1e9), 1),
        "unmemoised_p50_us": round(float(percentile(plain_us, 0.5)), 1),
        "unmemoised_p99_us": round(float(percentile(plain_us, 0.99)), 1),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
