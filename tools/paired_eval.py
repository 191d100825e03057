#!/usr/bin/env python3
"""Two models on the same pairs, pair by pair: each one's `placer suggest`
mask scored with the NumPy reference metric (python_tests/reference_metric.py),
and the mean paired difference of F1 (B − A) over all pairs with a bootstrap
95 % interval. `--categories` suggests only for pairs of those categories and
counts the others as unchanged (for models that differ only there, such as a
vote with and without `sampled`).

    python3 tools/paired_eval.py --pairs ../shared/data/world-v1/pairs/dev \\
        --a /tmp/vote-alone --b models/default --categories desk,loveseat_sofa,multi_seat_sofa
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "python_tests"))
import reference_metric as M  # noqa: E402
from ensemble_eval import suggested  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", required=True, help="folder of placer-pair/1 files")
    ap.add_argument("--a", required=True, help="model folder A (the baseline)")
    ap.add_argument("--b", required=True, help="model folder B")
    ap.add_argument("--categories", help="only pairs of these categories differ (comma-separated)")
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    only = set(args.categories.split(",")) if args.categories else None
    pairs_dir = Path(args.pairs)
    diffs, changed = [], []
    with tempfile.TemporaryDirectory(prefix="paired-") as tmp:
        for f in sorted(pairs_dir.glob("*.json")):
            pair = json.loads(f.read_text())
            if only is not None and pair["query"]["category"] not in only:
                diffs.append(0.0)
                continue
            truth = np.load(pairs_dir / pair["mask"]).astype(bool)
            a, b = (M.score_pair(pair, suggested(args.placer, m, pair, Path(tmp) / f"{side}-{f.stem}.npy",
                                                 Path(tmp)), truth).f1
                    for side, m in (("a", args.a), ("b", args.b)))
            diffs.append(b - a)
            changed.append(b - a)
    d = np.array(diffs)
    if len(d) == 0:
        sys.exit(f"{pairs_dir}: no pairs")
    rng = np.random.default_rng(0)
    means = [d[rng.integers(0, len(d), len(d))].mean() for _ in range(4000)]
    lo, hi = np.percentile(means, [2.5, 97.5])
    c = np.array(changed)
    print(f"{len(d)} pairs, {len(c)} suggested by both: F1 B - A {d.mean():+.4f} (95 % {lo:+.4f}..{hi:+.4f}); "
          f"B better on {(c > 0).sum()}, worse on {(c < 0).sum()}")


if __name__ == "__main__":
    main()
