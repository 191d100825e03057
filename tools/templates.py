#!/usr/bin/env python3
"""Counted templates for a model folder's `templates.json`
(crates/placer-infer/src/templates.rs): programs a category's training
pieces share, and how each category's answer joins them.

Every naive program of the training rooms (`placer extract`) becomes a
template, its references made variables of their kind (a wall, or an
object of its category): `and(and(attach(wall1,up),attach(obj1,left)),align(obj1))`
for a nightstand is "against a wall, at the left of a double bed, aligned
with it". A category's templates held by at least a `share` of its
training pieces are bound in a pair's scene in every way (distinct
variables, distinct entities) and or-ed, as the Rust side does. On the
`--pairs` (annotated pairs of training rooms) each category with at least
`--min-pairs` of them takes the best of: the model's answer alone, the
templates instead, both (`and`) or either (`or`), each at every share, by
mean F1 (the NumPy reference metric); an option whose mask holds more than
`--free-cap` of the collision-free cells on average is left out, since
"anywhere it fits" is no placement. Categories where the model's answer
is best are not written. `--naive` given again adds another set of
templates (another grammar's naive programs) to choose from; with
`--veto ROOMS`, a later set's option is kept only where it does not lower
its category's leave-one-out hit on those rooms below the first set's.
`--band-facts` adds sets of the first `--naive`'s pieces' band facts
(`tools/band_facts.py`: how far a piece stands from the walls), one per
`--band-quantiles` entry, each template's `gap` bands fitted on the pieces
that hold it.

    placer extract --data ../shared/data/world-v1 --out runs/naive.jsonl
    placer extract --data ../shared/data/world-v1 --grammar v2 --out runs/naive-v2.jsonl
    python3 tools/templates.py --naive runs/naive.jsonl --naive runs/naive-v2.jsonl --band-facts \\
        --scenes ../shared/data/world-v1/scenes/train.jsonl --pairs ../shared/data/world-v1/pairs/train-probe \\
        --model /tmp/vote-alone --veto runs/sh3d.jsonl --out templates.json

(docs/results.md, "Counted templates beside the vote", makes the files;
"Bands of gaps" adds `--band-facts`.)
"""

from __future__ import annotations

import argparse
import collections
import itertools
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "python_tests"))
sys.path.insert(0, str(REPO / "tools"))
import reference_executor as R  # noqa: E402
import band_facts as B  # noqa: E402
import reference_metric as M  # noqa: E402
import reference_validity as V  # noqa: E402
from ensemble_eval import suggested  # noqa: E402

FORMAT = "placer-templates/1"
REF = re.compile(r"\b(wall|obj)(\d+)\b")
VAR = re.compile(r"\{(\d+)\}")
MAX_BOUND_LEAVES = 512  # templates.rs's MAX_BOUND_LEAVES
MAX_BINDINGS_VISITED = 1 << 16  # and its MAX_BINDINGS_VISITED
JOINS = ("instead", "both", "either")


def template(program: str, objects: list[dict]) -> tuple[str, tuple[str, ...]]:
    """The program with its references as `{i}`, and each variable's kind."""
    names: dict[str, int] = {}
    kinds: list[str] = []

    def var(m: re.Match) -> str:
        if m.group(0) not in names:
            names[m.group(0)] = len(kinds)
            kinds.append("wall" if m.group(1) == "wall" else objects[int(m.group(2))]["category"])
        return "{%d}" % names[m.group(0)]

    return REF.sub(var, program), tuple(kinds)


def load_scenes(scenes: Path) -> dict[str, dict]:
    return {s["id"]: s for s in map(json.loads, scenes.read_text().splitlines())}


class TemplateSet:
    """One set of templates to choose from: per query category, how many
    training pieces hold each template, and for a template with bands
    (`gap` leaves, tools/band_facts.py) each holder's bounds to fit them on."""

    def __init__(self, name: str, rows, scenes: dict, quantile: float, pieces=None):
        """`rows`: (scene id, object index, program); `pieces`: the
        (scene id, object index) a share is of, by default the rows'."""
        rows = list(rows)
        self.name, self.quantile = name, quantile
        self.counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
        self.bands: dict[tuple, list] = collections.defaultdict(list)
        pieces = set((s, i) for s, i, _ in rows) if pieces is None else pieces
        self.pieces = collections.Counter(scenes[s]["objects"][i]["category"] for s, i in pieces)
        for scene_id, i, program in rows:
            objs = scenes[scene_id]["objects"]
            cat = objs[i]["category"]
            text, kinds = template(program, objs)
            text, band = B.generalised(text)
            self.counts[cat][(text, kinds)] += 1
            if band is not None:
                self.bands[(cat, text, kinds)].append(band)

    @classmethod
    def naive(cls, path: Path, scenes: dict) -> TemplateSet:
        """`placer extract`'s programs (no bands to fit)."""
        rows = ((r["scene"], r["object"], r["program"]) for r in map(json.loads, path.read_text().splitlines()))
        return cls(str(path), rows, scenes, 0.0)

    @classmethod
    def band_facts(cls, naive: Path, scenes: dict, categories, quantile: float) -> TemplateSet:
        """The band facts of the pieces `naive` holds programs of."""
        pieces = [(r["scene"], r["object"]) for r in map(json.loads, naive.read_text().splitlines())]
        rows = [(s, i, f) for s, i in pieces for f in B.facts(R.load_scene(scenes[s], categories), i)]
        # A share is of the category's pieces, with a fact or not.
        return cls(f"band facts at quantile {quantile}", rows, scenes, quantile, pieces)

    def kept(self, cat: str, share: float) -> list[tuple[str, tuple[str, ...], int]]:
        """The templates at least `share` of the category's pieces hold,
        most held first, their bands fitted."""
        counts = self.counts.get(cat, collections.Counter())
        need = max(1, share * self.pieces[cat])
        return [(B.fit(t, self.bands[(cat, t, k)], self.quantile), k, n)
                for (t, k), n in counts.most_common() if n >= need]


def bind_all(templates, scene: dict, checked) -> str | None:
    """The `or` of every binding of every template (templates.rs's bind_all)."""
    terms = bound_terms(templates, scene, checked)
    while len(terms) > 1:
        terms = [f"or({a},{b})" if b else a for a, b in itertools.zip_longest(terms[::2], terms[1::2])]
    return terms[0] if terms else None


def bound_terms(templates, scene: dict, checked) -> list[str]:
    """Every binding of every template, in the binary's order, within its
    leaf budget, each canonical form once."""
    entities: dict[str, list[str]] = {"wall": [f"wall{i}" for i in range(len(scene["floor"]))]}
    for i, o in enumerate(scene["objects"]):
        entities.setdefault(o["category"], []).append(f"obj{i}")
    terms, leaves, seen = [], 0, set()
    for text, kinds, _ in templates:
        per_term = len(VAR.findall(text))
        choices = itertools.product(*(entities.get(k, []) for k in kinds))
        for binding in itertools.islice(choices, MAX_BINDINGS_VISITED):
            if len(set(binding)) < len(binding):
                continue
            if leaves + per_term > MAX_BOUND_LEAVES:
                break
            term = VAR.sub(lambda m: binding[int(m.group(1))], text)
            key = canonical_key(R.parse_program(term))
            if key not in seen and checked(term):
                seen.add(key)
                terms.append(term)
                leaves += per_term
    return terms


def canonical_key(tree):
    """Equal for two programs of one canonical form (`Program::canonical`:
    each chain of one operator as the set of its operands), so a binding that
    only permutes a template's like variables, `far` from walls 0, 1 and 2
    or 1, 0 and 2, is bound once."""
    if tree[0] not in ("and", "or"):
        return tree
    operands, stack = set(), [tree]
    while stack:
        t = stack.pop()
        if t[0] == tree[0]:
            stack.extend(t[1:])
        else:
            operands.add(canonical_key(t))
    return next(iter(operands)) if len(operands) == 1 else (tree[0], frozenset(operands))


def checker(scene: dict, categories):
    """Whether a bound term passes the executor's check in `scene`
    (`reachable_by_arm` needs a reference that holds humans)."""
    sc = R.load_scene(scene, categories)

    def checked(term: str) -> bool:
        try:
            R.check_program(R.parse_program(term), sc)
            return True
        except R.PlacerError:
            return False

    return checked


def masks(args, pairs, counts, shares, tmp: Path):
    """Per pair: the model's mask, the free cells, and the templates' mask
    per (template set, share)."""
    cats = R.load_categories(args.categories)
    jobs = []
    for pair, _ in pairs:
        checked = checker(pair["scene"], cats)
        for (i, c), share in itertools.product(enumerate(counts), shares):
            program = bind_all(c.kept(pair["query"]["category"], share),
                               pair["scene"], checked)
            if program:
                q = pair["query"]
                jobs.append({"id": f"{pair['id']}@{i}@{share}", "scene": pair["scene"], "object": q["category"],
                             "size": q["size"], "program": program})
    (tmp / "jobs.jsonl").write_text("".join(json.dumps(j) + "\n" for j in jobs))
    p = subprocess.run([args.placer, "exec-batch", "--jobs", str(tmp / "jobs.jsonl"), "--out-dir", str(tmp / "t"),
                        "--resolution", str(pairs[0][0]["resolution"])], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(p.stderr.strip())
    for pair, truth in pairs:
        model = suggested(args.placer, args.model, pair, tmp / f"{pair['id']}.npy", tmp)
        sc, grid = M.pair_grid(pair, cats)
        free = V.validity(sc, pair["query"]["size"], grid, category=pair["query"]["category"]).astype(bool)
        by_share = {}
        for i, share in itertools.product(range(len(counts)), shares):
            f = tmp / "t" / f"{pair['id']}@{i}@{share}.npy"
            by_share[(i, share)] = np.load(f).astype(bool) if f.exists() else None
        yield pair, truth, grid, model, max(int(free.sum()), 1), by_share


def choose(args, pairs, counts, shares):
    """Per category: {option: (mean F1, mean share of the free cells)}."""
    scores: dict[str, dict] = collections.defaultdict(lambda: collections.defaultdict(list))
    with tempfile.TemporaryDirectory(prefix="templates-") as tmp:
        for pair, truth, grid, model, free, by_share in masks(args, pairs, counts, shares, Path(tmp)):
            cat = scores[pair["query"]["category"]]

            def add(option, m):
                cat[option].append((M.score_pair(pair, m, truth, grid=grid).f1, m.sum() / free))

            add(("model", None, None), model)
            for share, t in by_share.items():
                if t is None:  # nothing binds: the model's answer stands
                    t_, both, either = model, model, model
                else:
                    t_, both, either = t, t & model, t | model
                for join, m in zip(JOINS, (t_, both, either)):
                    add((join, *share), m)
    return {c: {o: tuple(np.mean(v, axis=0)) for o, v in opts.items()} for c, opts in scores.items()}


def best_options(args, pairs, table, sets) -> dict:
    """Per category, the best option of the template sets `sets` where it
    beats the model's answer (else None)."""
    best = {}
    for cat, opts in table.items():
        n = sum(1 for pair, _ in pairs if pair["query"]["category"] == cat)
        base = opts[("model", None, None)][0]
        allowed = [o for o, (f1, area) in opts.items()
                   if o[0] != "model" and o[1] in sets and area <= args.free_cap]
        b = max(allowed, key=lambda o: opts[o][0], default=None)
        best[cat] = b if n >= args.min_pairs and b is not None and opts[b][0] > base + args.min_gain else None
    return best


def document(counts, chosen) -> dict:
    entries = {c: {"join": o[0], "templates": [{"program": t, "kinds": list(k), "pieces": p}
                                               for t, k, p in counts[o[1]].kept(c, o[2])]}
               for c, o in sorted(chosen.items()) if o is not None}
    return {"format": FORMAT, "categories": entries}


def loo_hits(args, doc: dict, tmp: Path) -> dict:
    """Per category, the leave-one-out hit on `--veto` of the model joined with `doc`."""
    model = tmp / "veto-model"
    shutil.rmtree(model, ignore_errors=True)
    # Links, not copies: the weights are tens of megabytes and only
    # templates.json differs.
    shutil.copytree(Path(args.model).resolve(), model, copy_function=os.symlink)
    (model / "templates.json").write_text(json.dumps(doc))
    p = subprocess.run([args.placer, "eval", "--model", str(model), "--leave-one-out", args.veto, "--json"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(p.stderr.strip())
    return {c: v[1] for c, v in json.loads(p.stdout)["per_category"].items()}


def veto(args, counts, chosen: dict, first: dict) -> dict:
    """`chosen`, where an option of a later template set lowers the
    leave-one-out hit on `--veto`'s rooms, replaced by `first`'s (the
    first set's) option for that category."""
    with tempfile.TemporaryDirectory(prefix="templates-veto-") as tmp:
        a = loo_hits(args, document(counts, chosen), Path(tmp))
        b = loo_hits(args, document(counts, first), Path(tmp))
    out = dict(chosen)
    for c, o in chosen.items():
        if o is not None and o[1] != 0 and a.get(c, 0.0) < b.get(c, 0.0):
            print(f"{c}: {o[0]} of {counts[o[1]].name} vetoed (hit {a[c]:.3f} against {b[c]:.3f} on {args.veto})")
            out[c] = first[c]
    return out


def write_choice(args, pairs, counts, table, chosen) -> None:
    """The choice, printed and written to `--out` (and every option's
    figures beside it, as `.choice.json`)."""
    print(f"{'category':<20} {'pairs':>5} {'model':>6}  chosen")
    for cat in sorted(table):
        n = sum(1 for pair, _ in pairs if pair["query"]["category"] == cat)
        base, o = table[cat][("model", None, None)][0], chosen[cat]
        if o is None:
            print(f"{cat:<20} {n:>5} {base:>6.3f}  the model's answer")
            continue
        f1, area = table[cat][o]
        print(f"{cat:<20} {n:>5} {base:>6.3f}  {o[0]} at share {o[2]} of {counts[o[1]].name}: {f1:.3f}"
              f" ({len(counts[o[1]].kept(cat, o[2]))} templates, {area:.2f} of the free cells)")
    Path(args.out).write_text(json.dumps(document(counts, chosen), indent=1) + "\n")
    (Path(args.out).with_suffix(".choice.json")).write_text(json.dumps(
        {"chosen": {c: {"join": o[0], "naive": counts[o[1]].name, "share": o[2]}
                    for c, o in sorted(chosen.items()) if o is not None},
         "options": {c: {"@".join(map(str, o)): v for o, v in opts.items()} for c, opts in table.items()}},
        indent=1) + "\n")


def baseline(args, counts, table, pairs_dir: str) -> None:
    """Counted templates alone, no model, scored on `pairs_dir`: each
    category's templates at the share whose `instead` option scored best
    where it was chosen (else 0.03); where none of them binds, every
    template of the category; where none binds at all, the empty mask."""
    cats = R.load_categories(args.categories)
    pairs = M.load_pairs(pairs_dir)
    jobs = []
    for pair, _ in pairs:
        q = pair["query"]
        c, cat = counts[0], q["category"]
        opts = {o: v for o, v in table.get(q["category"], {}).items()
                if o[:2] == ("instead", 0) and v[1] <= args.free_cap}
        share = max(opts, key=lambda o: opts[o][0])[2] if opts else 0.03
        checked = checker(pair["scene"], cats)
        program = bind_all(c.kept(cat, share), pair["scene"], checked) or bind_all(c.kept(cat, 0.0), pair["scene"], checked)
        if program:
            jobs.append({"id": pair["id"], "scene": pair["scene"], "object": q["category"], "size": q["size"],
                         "program": program})
    with tempfile.TemporaryDirectory(prefix="templates-") as tmp:
        (Path(tmp) / "jobs.jsonl").write_text("".join(json.dumps(j) + "\n" for j in jobs))
        p = subprocess.run([args.placer, "exec-batch", "--jobs", str(Path(tmp) / "jobs.jsonl"), "--out-dir", tmp,
                            "--resolution", str(pairs[0][0]["resolution"])], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(p.stderr.strip())
        scores = []
        for pair, truth in pairs:
            f = Path(tmp) / f"{pair['id']}.npy"
            scores.append(M.score_pair(pair, np.load(f).astype(bool) if f.exists() else np.zeros_like(truth), truth))
    for row in M.aggregate([pair["scene"]["room_type"] for pair, _ in pairs], scores):
        print(f"templates alone on {pairs_dir}: {row['room_type']:<11} {row['pairs']:>4} pairs  F1 {row['f1']:.3f}"
              f"  P {row['precision']:.3f}  R {row['recall']:.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--naive", required=True, action="append",
                    help="placer extract's JSON lines; again for another grammar's (each a set of its own)")
    ap.add_argument("--scenes", required=True, help="the training scenes they came from")
    ap.add_argument("--pairs", required=True, help="annotated pairs of training rooms to choose on")
    ap.add_argument("--model", required=True, help="the model folder whose answers are joined (no templates.json)")
    ap.add_argument("--out", required=True, help="templates.json to write")
    ap.add_argument("--shares", default="0.003,0.006,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1,0.15,0.2,0.3,0.45")
    ap.add_argument("--min-pairs", type=int, default=3, help="pairs a category needs to be chosen for")
    ap.add_argument("--min-gain", type=float, default=0.0, help="F1 an option must gain over the model's answer")
    ap.add_argument("--free-cap", type=float, default=0.5, help="most of the free cells an option may hold")
    ap.add_argument("--veto", help="rooms (JSON lines) where a later --naive set's option may not lower"
                    " a category's leave-one-out hit below the first set's")
    ap.add_argument("--band-facts", action="store_true",
                    help="add a set of the band facts (tools/band_facts.py) of the first --naive's pieces")
    ap.add_argument("--band-quantiles", default="0.02,0.1,0.2",
                    help="how much of a template's holders may fall outside its fitted band, at each end;"
                    " a set of band facts for each")
    ap.add_argument("--baseline", help="also score the first --naive's templates alone, no model, on these pairs")
    ap.add_argument("--categories", default=str(REPO / "data/default/categories.json"),
                    help="the category table (default: the one the binary embeds)")
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    args = ap.parse_args()
    if (Path(args.model) / "templates.json").exists():
        sys.exit(f"{args.model}: already holds templates.json; choose on the model's own answers")
    scenes = load_scenes(Path(args.scenes))
    counts = [TemplateSet.naive(Path(n), scenes) for n in args.naive]
    if args.band_facts:
        cats = R.load_categories(args.categories)
        counts += [TemplateSet.band_facts(Path(args.naive[0]), scenes, cats, float(q))
                   for q in args.band_quantiles.split(",")]
    pairs = M.load_pairs(args.pairs)
    table = choose(args, pairs, counts, [float(s) for s in args.shares.split(",")])
    chosen = best_options(args, pairs, table, range(len(counts)))
    if args.veto and len(counts) > 1:
        chosen = veto(args, counts, chosen, best_options(args, pairs, table, [0]))
    write_choice(args, pairs, counts, table, chosen)
    if args.baseline:
        baseline(args, counts, table, args.baseline)


if __name__ == "__main__":
    main()
