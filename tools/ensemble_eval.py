#!/usr/bin/env python3
"""Several models voting, measured offline: each model's `placer suggest`
mask on every pair, then for each subset of the models and each vote
(a cell kept where at least `need` of them set it) the F1 against the
pairs' exhaustive masks, with the NumPy reference metric
(python_tests/reference_metric.py). Prints each subset's mean F1 and its
paired difference from the first model, with a bootstrap 95 % interval
over the pairs. A vote of programs is itself a program (an `or` of `and`s):
a model folder with `vote.json` and `voters/` answers with it.

    python3 tools/ensemble_eval.py --pairs ../shared/data/world-v1/pairs/dev \\
        --models models/default,runs/wv1-spq-m2-s1,runs/wv1-spq-m2-12 --cache /tmp/ensemble
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "python_tests"))
import reference_metric as M  # noqa: E402


def suggested(placer: str, model: str, pair: dict, out: Path, work: Path) -> np.ndarray:
    """The model's mask for the pair (cached in `out`)."""
    if not out.exists():
        scene = work / "scene.json"
        scene.write_text(json.dumps(pair["scene"]))
        q = pair["query"]
        cmd = [placer, "suggest", str(scene), "--object", q["category"], "--size", *map(str, q["size"]),
               "--resolution", str(pair["resolution"]), "--model", model, "--out", str(out)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"{model} on {pair['id']}: {p.stderr.strip()}")
    return np.load(out).astype(bool)


def interval(d: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    means = [d[rng.integers(0, len(d), len(d))].mean() for _ in range(2000)]
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(lo), float(hi)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", required=True, help="folder of placer-pair/1 files")
    ap.add_argument("--models", required=True, help="model folders, comma-separated (the first is the baseline)")
    ap.add_argument("--cache", help="folder keeping each model's masks between calls")
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    models = args.models.split(",")
    cache = Path(args.cache or tempfile.mkdtemp(prefix="ensemble-"))
    cache.mkdir(parents=True, exist_ok=True)
    pairs_dir = Path(args.pairs)
    rows = []
    for f in sorted(pairs_dir.glob("*.json")):
        pair = json.loads(f.read_text())
        truth = np.load(pairs_dir / pair["mask"]).astype(bool)
        masks = [suggested(args.placer, m, pair, cache / f"{m.replace('/', '_')}__{f.stem}.npy", cache)
                 for m in models]
        rows.append((pair, truth, masks))

    def f1s(idx: tuple[int, ...], need: int) -> np.ndarray:
        return np.array([M.score_pair(p, np.sum([ms[i] for i in idx], axis=0) >= need, t).f1
                         for p, t, ms in rows])

    rng = np.random.default_rng(0)
    base = f1s((0,), 1)
    print(f"{len(rows)} pairs; F1 of each vote, and its paired difference from {models[0]}")
    for i, m in enumerate(models):
        print(f"  {m}: {f1s((i,), 1).mean():.3f}")
    for k in range(2, len(models) + 1):
        for idx in itertools.combinations(range(len(models)), k):
            for need in range(1, k + 1):
                s = f1s(idx, need)
                lo, hi = interval(s - base, rng)
                names = "+".join(str(i) for i in idx)
                print(f"  models {names}, >= {need} of {k}: {s.mean():.3f} ({(s - base).mean():+.3f}, 95 % {lo:+.3f}..{hi:+.3f})")


if __name__ == "__main__":
    main()
