#!/usr/bin/env python3
"""Which categories a voting model should answer with what its generators
draw (`vote.json`'s `sampled`, crates/placer-infer/src/vote.rs): scores
the model on a folder of pairs twice, with its vote alone and with every
category sampled, and prints each category's F1 both ways. The categories
whose F1 rises are the choice; it prints the `vote.json` that names them.
Choose on pairs the figures you report do not use (`pairs/train-probe`):

    python3 tools/choose_sampled.py --model models/default \\
        --pairs ../shared/data/world-v1/pairs/train-probe
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def variant(model: Path, vote: dict, where: Path) -> Path:
    """A model folder of `model`'s files (linked) with its own vote.json."""
    where.mkdir(parents=True)
    for part in model.iterdir():
        if part.name != "vote.json":
            (where / part.name).symlink_to(part.resolve())
    (where / "vote.json").write_text(json.dumps(vote))
    return where


def per_category(placer: str, model: Path, pairs: str) -> dict[str, tuple[int, float]]:
    p = subprocess.run([placer, "eval", "--model", str(model), "--pairs", pairs, "--json"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"placer eval --model {model}: {p.stderr.strip()}")
    return {c["category"]: (c["pairs"], c["f1"]) for c in json.loads(p.stdout)["per_category"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True, help="a voting model folder (with vote.json)")
    ap.add_argument("--pairs", required=True, help="folder of placer-pair/1 files to choose on")
    ap.add_argument("--samples", type=int, default=8, help="draws per generator")
    ap.add_argument("--temperature", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    model = Path(args.model)
    vote = json.loads((model / "vote.json").read_text())
    plain = {k: v for k, v in vote.items() if k != "sampled"}
    table = json.loads((model / "categories.json").read_text())
    names = sorted(c["name"] for c in table["categories"])
    every = dict(plain, sampled={"categories": names, "samples": args.samples,
                                 "temperature": args.temperature, "seed": args.seed})
    with tempfile.TemporaryDirectory(prefix="choose-sampled-") as tmp:
        a = per_category(args.placer, variant(model, plain, Path(tmp) / "vote"), args.pairs)
        b = per_category(args.placer, variant(model, every, Path(tmp) / "sampled"), args.pairs)
    print(f"{'category':<20} pairs  vote  +drawn")
    chosen = []
    for c in sorted(a):
        n, f_vote = a[c]
        f_drawn = b[c][1]
        chosen += [c] if f_drawn > f_vote else []
        print(f"{c:<20} {n:>5}  {f_vote:.3f}  {f_drawn:.3f}{'  <' if f_drawn > f_vote else ''}")
    print(json.dumps(dict(plain, sampled={"categories": chosen, "samples": args.samples,
                                          "temperature": args.temperature, "seed": args.seed})))


if __name__ == "__main__":
    main()
