#!/usr/bin/env python3
"""Runs `placer search-step` for a set of search-rule variants and prints
their target F1 per step, overall and for the categories and room types
that lose most (a markdown table). Each variant's config and output are
written to --out (one `NAME.config.json` and `NAME.json` each), so the
table can be rebuilt from the files with --table-only.

    python3 tools/search_step_sweep.py --out docs/runs/search-step [--pairs DIR] [--steps 3] [--table-only]
    python3 tools/search_step_sweep.py --out docs/runs/judge-iteration-0 --table-only --names base base-seed1

With --names the table shows those outputs of --out (any search-step
`--json` files, such as the offline judge's) instead of the variants.
With --audit a second table shows the classifier's cell audit: cell and
candidate ROC-AUC at step 1 and at the last step, and the cell AUC of
each category at step 1 (outputs written before the audit existed are
left out of it).

A variant is the base config (--base, default the shipped run's
models/default/config.json) with some `search` fields set.
"""

import argparse
import json
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
VARIANTS = {
    "shipped": {},
    "threshold-0.8": {"threshold": 0.8},
    "threshold-0.9": {"threshold": 0.9},
    "modes-2": {"modes_per_orientation": 2},
    "least-relaxed-first": {"least_relaxed_first": True},
    "least-relaxed-first-modes-2": {"least_relaxed_first": True, "modes_per_orientation": 2},
    "relative-0.05": {"score_relative_margin": 0.05},
    "relative-0": {"score_relative_margin": 0.0},
    "relative-minus-0.02": {"score_relative_margin": -0.02},
    "relative-minus-0.02-modes-2": {"score_relative_margin": -0.02, "modes_per_orientation": 2},
    "relative-minus-0.05": {"score_relative_margin": -0.05},
    "relative-minus-0.1": {"score_relative_margin": -0.1},
}
CATEGORIES = ["nightstand", "corner_side_table", "tv_stand", "desk", "multi_seat_sofa"]
ROOMS = ["bedroom", "diningroom", "library", "livingroom"]


def run(placer, base, pairs, steps, out):
    out.mkdir(parents=True, exist_ok=True)
    for name, fields in VARIANTS.items():
        config = json.loads(Path(base).read_text())
        config["search"].update(fields)
        cfile = out / f"{name}.config.json"
        cfile.write_text(json.dumps(config, indent=1) + "\n")
        p = subprocess.run(
            [placer, "search-step", "--pairs", pairs, "--config", str(cfile), "--steps", str(steps), "--json"],
            capture_output=True, text=True, check=True)
        (out / f"{name}.json").write_text(p.stdout)


def table(out, names, categories):
    head = ["variant", "F1 by step", "P", "R"] + categories + ROOMS
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in names:
        f = out / f"{name}.json"
        if not f.exists():
            continue
        steps = json.loads(f.read_text())
        last = steps[-1]["table"]
        cat = {c["category"]: c["f1"] for c in last["per_category"]}
        room = {r["room_type"]: r["f1"] for r in last["rows"]}
        f1 = " → ".join(f"{s['table']['rows'][-1]['f1']:.3f}" for s in steps)
        row = [name, f1, f"{last['rows'][-1]['precision']:.3f}", f"{last['rows'][-1]['recall']:.3f}"]
        row += [f"{cat[c]:.3f}" for c in categories] + [f"{room[r]:.3f}" for r in ROOMS]
        lines.append("| " + " | ".join(row) + " |")
    print("\n".join(lines))


def audit_table(out, names, categories):
    head = ["variant", "cell AUC 1 / last", "candidate AUC 1 / last"] + categories
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in names:
        f = out / f"{name}.json"
        if not f.exists():
            continue
        audits = [s["classifier"] for s in json.loads(f.read_text()) if "classifier" in s]
        if not audits:
            continue
        first, last = audits[0], audits[-1]
        cat = first["by_category"]
        row = [name, f"{first['cell_auc']:.3f} / {last['cell_auc']:.3f}",
               f"{first['candidate_auc']:.3f} / {last['candidate_auc']:.3f}"]
        row += [f"{cat[c][2]:.3f}" if c in cat else "-" for c in categories]
        lines.append("| " + " | ".join(row) + " |")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    ap.add_argument("--base", default=str(REPO / "models/default/config.json"))
    ap.add_argument("--pairs", default=str(REPO.parent / "shared/data/world-v1/pairs/dev"))
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--table-only", action="store_true")
    ap.add_argument("--names", nargs="+", help="outputs of --out to tabulate (default: the variants)")
    ap.add_argument("--categories", nargs="+", default=CATEGORIES)
    ap.add_argument("--audit", action="store_true", help="also the classifier's cell audit")
    a = ap.parse_args()
    if not a.table_only:
        run(a.placer, a.base, a.pairs, a.steps, a.out)
    names = a.names or list(VARIANTS)
    table(a.out, names, a.categories)
    if a.audit:
        print()
        audit_table(a.out, names, a.categories)


if __name__ == "__main__":
    main()
