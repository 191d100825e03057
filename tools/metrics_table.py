#!/usr/bin/env python3
"""Markdown tables of `placer bootstrap` runs, for the README.

    python tools/metrics_table.py RUN/metrics.jsonl            # one run, every column
    python tools/metrics_table.py FULL/metrics.jsonl SPARSE/metrics.jsonl --side-by-side
    python tools/metrics_table.py RUN/metrics.jsonl --probe nightstand,desk   # a run with --probe
    python tools/metrics_table.py RUN/metrics.jsonl --probe nightstand --joined   # and --templates
"""

import argparse
import json


def records(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def fmt(x):
    return "–" if x is None else f"{x:.3f}"


def full_table(rs):
    head = (
        "| iter | precision | recall | F1 | hit | oriented F1 | real LOO hit | real LOO area "
        "| programs changed | mean mask cells | candidates proposed / kept / accepted "
        "| s fine-tune / search / score | s total |"
    )
    lines = [head, "|" + "---|" * 13]
    for r in rs:
        v, c, s = r["val"], r["candidates"], r["seconds"]
        lines.append(
            f"| {r['iteration']} | {fmt(v['precision'])} | {fmt(v['recall'])} | {fmt(v['f1'])} "
            f"| {fmt(v['hit'])} | {fmt(v['oriented_f1'])} | {fmt(r['loo_hit'])} | {fmt(r['loo_area'])} "
            f"| {r['programs_changed']} | {r['mean_mask_cells']:.0f} "
            f"| {c['proposed']} / {c.get('kept', c.get('filtered'))} / {c['accepted']} "
            f"| {s['finetune']:.0f} / {s['search']:.0f} / {s['score']:.0f} | {s['total']:.0f} |"
        )
    return "\n".join(lines)


def side_by_side(a, b, names=("full", "5 %")):
    cols = ["P", "R", "F1", "hit"]
    head = "| iter | " + " | ".join(f"{n} {c}" for n in names for c in cols) + " |"
    lines = [head, "|" + "---|" * (1 + 2 * len(cols))]
    for ra, rb in zip(a, b):
        cells = []
        for r in (ra, rb):
            v = r["val"]
            cells += [fmt(v["precision"]), fmt(v["recall"]), fmt(v["f1"]), fmt(v["hit"])]
        lines.append(f"| {ra['iteration']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def probe_table(rs, categories, joined=False):
    """Per iteration: the loop's targets and the generator on the probe
    pairs (F1, P, R), and both F1s for each room type (where the records
    have them) and each of `categories`; with `joined`,
    both joined with the run's templates (a run with `--templates`), and
    the generator's dev F1 raw and joined."""
    probes = [r["probe"] for r in rs if r.get("probe")]
    rooms = sorted(probes[0].get("f1_by_room_type", {})) if probes else []
    head = "| iter | targets F1 (P / R) | generator F1 (P / R) | gap |" + "".join(
        f" {c} targets / generator |" for c in rooms + categories
    )
    if joined:
        head = "| iter | joined: targets F1 (P / R) | generator F1 (P / R) | gap |" + "".join(
            f" {c} |" for c in rooms + categories
        ) + " dev F1, generator / joined |"
    lines = [head, "|" + "---|" * (4 + len(rooms) + len(categories) + joined)]
    for r in rs:
        p = r.get("probe")
        if joined and p is not None:
            if p.get("joined") is None:
                raise SystemExit("--joined: this run's records have no joined figures (a run with --templates has)")
            p = p["joined"]
        if p is None:
            continue
        t, m = p["targets"], p["model"]
        cells = [
            f"{fmt(t['f1'])} ({fmt(t['precision'])} / {fmt(t['recall'])})",
            f"{fmt(m['f1'])} ({fmt(m['precision'])} / {fmt(m['recall'])})",
            f"{t['f1'] - m['f1']:+.3f}",
        ]
        for c in rooms:
            tc, mc = p.get("f1_by_room_type", {}).get(c, (None, None))
            cells.append(f"{fmt(tc)} / {fmt(mc)}")
        for c in categories:
            tc, mc = p["f1_by_category"].get(c, (None, None))
            cells.append(f"{fmt(tc)} / {fmt(mc)}")
        if joined:
            cells.append(f"{fmt(r['val']['f1'])} / {fmt(r['val_joined']['f1'])}")
        lines.append(f"| {r['iteration']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--side-by-side", action="store_true")
    ap.add_argument("--probe", metavar="CATEGORIES", help="the probe table, with these categories")
    ap.add_argument("--joined", action="store_true", help="with --probe: the figures joined with the templates")
    a = ap.parse_args()
    if a.joined and a.probe is None:
        ap.error("--joined: only with --probe")
    if a.probe is not None:
        cats = [c for c in a.probe.split(",") if c]
        for path in a.runs:
            print(probe_table(records(path), cats, a.joined))
    elif a.side_by_side:
        print(side_by_side(records(a.runs[0]), records(a.runs[1])))
    else:
        for path in a.runs:
            rs = records(path)
            total = sum(r["seconds"]["total"] for r in rs)
            print(f"<!-- {path}: {total / 60:.1f} min of iterations -->")
            print(full_table(rs))


if __name__ == "__main__":
    main()
