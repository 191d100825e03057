#!/usr/bin/env python3
"""Offline: what a category's counted templates would answer if a binding
gave way to a more specific one. Each template of `models/default/templates.json`
is bound term by term in each pair's room (as tools/templates.py binds them)
and run with `placer exec-batch`; the union of the terms is `and`-ed with the
model's answer (the `both` join) and scored with the reference metric, once
with every term that holds a cell and once with only the terms that no held
term of their leaves and more narrows. Prints each pair's F1 both ways and
the means.

    python3 tools/specific_bindings.py PAIRS_DIR [--category corner_side_table] [--model /tmp/vote-alone]

(`/tmp/vote-alone`: models/default/ without templates.json.)
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "python_tests"))
sys.path.insert(0, str(REPO / "tools"))
import reference_executor as R  # noqa: E402
import reference_metric as M  # noqa: E402
import templates as T  # noqa: E402
from ensemble_eval import suggested  # noqa: E402


def terms_of(pair: dict, templates, checked) -> list[str]:
    """Every binding of every template that passes the executor's check."""
    scene = pair["scene"]
    entities = {"wall": [f"wall{i}" for i in range(len(scene["floor"]))]}
    for i, o in enumerate(scene["objects"]):
        entities.setdefault(o["category"], []).append(f"obj{i}")
    terms = []
    for text, kinds, _ in templates:
        for b in itertools.product(*(entities.get(k, []) for k in kinds)):
            term = T.VAR.sub(lambda m: b[int(m.group(1))], text)
            if len(set(b)) == len(b) and term not in terms and checked(term):
                terms.append(term)
    return terms


def leaves(term: str) -> frozenset:
    return frozenset(map(str, R.iter_leaves(R.parse_program(term))))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", help="folder of placer-pair/1 files")
    ap.add_argument("--category", default="corner_side_table")
    ap.add_argument("--model", default="/tmp/vote-alone", help="the model folder without templates")
    ap.add_argument("--work", default="/tmp/specific-bindings", help="scratch folder")
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    entry = json.loads((REPO / "models/default/templates.json").read_text())["categories"][args.category]
    templates = [(t["program"], tuple(t["kinds"]), t["pieces"]) for t in entry["templates"]]
    cats = R.load_categories(str(REPO.parent / "shared/data/world-v1/categories.json"))
    work = Path(args.work)
    work.mkdir(exist_ok=True)
    pairs, jobs = {}, []
    for path in sorted(Path(args.pairs).glob("*.json")):
        pair = json.loads(path.read_text())
        if pair["query"]["category"] != args.category:
            continue
        terms = terms_of(pair, templates, T.checker(pair["scene"], cats))
        pairs[pair["id"]] = (path.parent, pair, terms)
        jobs += [{"id": f"{pair['id']}@{n}", "scene": pair["scene"], "object": args.category,
                  "size": pair["query"]["size"], "program": t} for n, t in enumerate(terms)]
    (work / "jobs.jsonl").write_text("".join(json.dumps(j) + "\n" for j in jobs))
    subprocess.run([args.placer, "exec-batch", "--jobs", str(work / "jobs.jsonl"), "--out-dir", str(work / "t")],
                   check=True, capture_output=True)
    scores = []
    for pid, (folder, pair, terms) in pairs.items():
        truth = M.load_truth(folder / pair["mask"])
        model = suggested(args.placer, args.model, pair, work / f"{pid}.model.npy", work)
        masks = [np.load(work / "t" / f"{pid}@{n}.npy").astype(bool) for n in range(len(terms))]
        held = [n for n, m in enumerate(masks) if m.any()]
        sets = {n: leaves(terms[n]) for n in held}
        specific = [n for n in held if not any(sets[j] > sets[n] for j in held)]

        def f1(kept):
            union = np.zeros_like(model)
            for n in kept:
                union |= masks[n]
            return M.score_pair(pair, union & model, truth).f1

        scores.append((f1(held), f1(specific)))
        print(f"{pid}  {scores[-1][0]:.2f} -> {scores[-1][1]:.2f}  ({len(held)} held terms, {len(specific)} kept)")
    every, kept = np.mean(scores, axis=0)
    print(f"mean F1 over {len(scores)} pairs: every held term {every:.3f}, the most specific {kept:.3f}")


if __name__ == "__main__":
    main()
