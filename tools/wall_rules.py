#!/usr/bin/env python3
"""Two hand-written programs as baselines for pieces that stand at walls,
scored per category with the NumPy reference metric: against any wall in
any orientation (the `or` of `attach(wallN,up)` over the room's walls), and
against any wall with its back to it (each `attach(wallN,up)` with
`align(wallN)`). A learned answer below the first for a category misses
spots a rule without learning finds.

    python3 tools/wall_rules.py --pairs ../shared/data/world-v1/pairs/dev --categories desk,multi_seat_sofa
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "python_tests"))
import reference_metric as M  # noqa: E402


def any_of(terms: list[str]) -> str:
    out = terms[0]
    for t in terms[1:]:
        out = f"or({out},{t})"
    return out


def rules(walls: int) -> dict[str, str]:
    return {
        "any wall, any orientation": any_of([f"attach(wall{i},up)" for i in range(walls)]),
        "any wall, back to it": any_of([f"and(attach(wall{i},up),align(wall{i}))" for i in range(walls)]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", required=True, help="folder of placer-pair/1 files")
    ap.add_argument("--categories", required=True, help="comma-separated")
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    pairs_dir = Path(args.pairs)
    scores: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    with tempfile.TemporaryDirectory(prefix="wall-rules-") as tmp:
        scene, out = Path(tmp) / "scene.json", Path(tmp) / "mask.npy"
        for f in sorted(pairs_dir.glob("*.json")):
            pair = json.loads(f.read_text())
            q = pair["query"]
            if q["category"] not in args.categories.split(","):
                continue
            truth = np.load(pairs_dir / pair["mask"]).astype(bool)
            scene.write_text(json.dumps(pair["scene"]))
            for name, program in rules(len(pair["scene"]["floor"])).items():
                p = subprocess.run([args.placer, "exec", str(scene), "--object", q["category"], "--size",
                                    *map(str, q["size"]), "--resolution", str(pair["resolution"]),
                                    "--program", program, "--out", str(out)], capture_output=True, text=True)
                if p.returncode != 0:
                    sys.exit(f"{pair['id']}: {p.stderr.strip()}")
                s = M.score_pair(pair, np.load(out).astype(bool), truth)
                scores.setdefault((q["category"], name), []).append((s.f1, s.precision, s.recall))
    if not scores:
        sys.exit(f"{pairs_dir}: no pair of {args.categories}")
    for (cat, name), v in scores.items():
        f1, p, r = np.mean(v, axis=0)
        print(f"{cat:<18} {len(v):>3} pairs  {name:<26} F1 {f1:.3f}  P {p:.3f}  R {r:.3f}")


if __name__ == "__main__":
    main()
