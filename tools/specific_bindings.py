#!/usr/bin/env python3
"""Offline: what counted templates answer if a binding gives way to a more
specific one (templates.json's `specific`, crates/placer-infer/src/templates.rs).
Each category's templates are bound in each pair's room as the binary binds
them (tools/templates.py's `bound_terms`), term by term, and run with `placer
exec-batch`; the terms that hold a cell are joined with the model's answer
by the category's join and scored with the reference metric, once with
every such term and once with only those that no held term of their leaves
and more narrows. Prints, per category, the mean F1 both ways; with `--out`,
writes the templates file with `specific` set where it scores higher.

    python3 tools/specific_bindings.py PAIRS_DIR [--templates FILE] [--categories a,b] [--out FILE]

`--model` is the model folder without templates.json (default
/tmp/vote-alone: models/default/ with its other files).
"""

from __future__ import annotations

import argparse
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


def leaves(term: str) -> frozenset | None:
    """A conjunction's leaves; None where the term has an `or`."""
    tree = R.parse_program(term)
    if any(t[0] == "or" for t in subtrees(tree)):
        return None
    return frozenset(map(str, R.iter_leaves(tree)))


def subtrees(tree):
    yield tree
    if tree[0] in ("and", "or"):
        yield from subtrees(tree[1])
        yield from subtrees(tree[2])


def most_specific(terms: list[str], held: list[int]) -> list[int]:
    """Of the held terms (indices), those no held conjunction of their
    leaves and more narrows (templates.rs's `readable` with `specific`)."""
    sets = {n: leaves(terms[n]) for n in held}
    return [n for n in held if sets[n] is None
            or not any(sets[j] is not None and sets[j] > sets[n] for j in held)]


def held_union(terms: list[str], masks: list, specific: bool):
    """The union of the terms' masks that hold a cell (of only the most
    specific, with `specific`): empty where none holds, as the binary's
    answer is; None where nothing bound at all."""
    if not terms:
        return None
    held = [n for n, m in enumerate(masks) if m.any()]
    kept = most_specific(terms, held) if specific else held
    union = np.zeros_like(masks[0])
    for n in kept:
        union |= masks[n]
    return union


def joined(join: str, union, model):
    return {"instead": union, "both": union & model, "either": union | model}[join]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", help="folder of placer-pair/1 files")
    ap.add_argument("--templates", default=str(REPO / "models/default/templates.json"))
    ap.add_argument("--categories", help="only these (comma-separated); default: every category of the file")
    ap.add_argument("--out", help="templates.json to write, with `specific` where it scores higher")
    ap.add_argument("--model", default="/tmp/vote-alone", help="the model folder without templates")
    ap.add_argument("--work", default="/tmp/specific-bindings", help="scratch folder")
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    doc = json.loads(Path(args.templates).read_text())
    only = set(args.categories.split(",")) if args.categories else set(doc["categories"])
    cats = R.load_categories(str(REPO.parent / "shared/data/world-v1/categories.json"))
    work = Path(args.work)
    work.mkdir(exist_ok=True)
    pairs, jobs = {}, []
    for path in sorted(Path(args.pairs).glob("*.json")):
        pair = json.loads(path.read_text())
        cat = pair["query"]["category"]
        if cat not in only:
            continue
        entry = doc["categories"][cat]
        templates = [(t["program"], tuple(t["kinds"]), t["pieces"]) for t in entry["templates"]]
        terms = T.bound_terms(templates, pair["scene"], T.checker(pair["scene"], cats))
        pairs[pair["id"]] = (path.parent, pair, terms)
        jobs += [{"id": f"{pair['id']}@{n}", "scene": pair["scene"], "object": cat,
                  "size": pair["query"]["size"], "program": t} for n, t in enumerate(terms)]
    (work / "jobs.jsonl").write_text("".join(json.dumps(j) + "\n" for j in jobs))
    subprocess.run([args.placer, "exec-batch", "--jobs", str(work / "jobs.jsonl"), "--out-dir", str(work / "t")],
                   check=True, capture_output=True)
    scores: dict[str, list] = {}
    for pid, (folder, pair, terms) in pairs.items():
        cat = pair["query"]["category"]
        truth = M.load_truth(folder / pair["mask"])
        model = suggested(args.placer, args.model, pair, work / f"{pid}.model.npy", work)
        masks = [np.load(work / "t" / f"{pid}@{n}.npy").astype(bool) for n in range(len(terms))]

        def f1(specific: bool) -> float:
            union = held_union(terms, masks, specific)
            if union is None:  # nothing binds: the model's answer stands
                return M.score_pair(pair, model, truth).f1
            return M.score_pair(pair, joined(doc["categories"][cat]["join"], union, model), truth).f1

        scores.setdefault(cat, []).append((f1(False), f1(True)))
    print(f"{'category':<20} pairs  every held term  the most specific")
    for cat, s in sorted(scores.items()):
        every, kept = np.mean(s, axis=0)
        print(f"{cat:<20} {len(s):5d}  {every:15.3f}  {kept:17.3f}")
        if args.out and kept > every:
            entry = doc["categories"][cat]
            doc["categories"][cat] = {"join": entry["join"], "specific": True, "templates": entry["templates"]}
    if args.out:
        Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
