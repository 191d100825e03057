#!/usr/bin/env python3
"""Prints the training side-by-side table (markdown) from a speed record
folder: `torch-generator.json` and `torch-classifier.json` (the PyTorch
reference's `bench.py` output) and one or more `bench-train*.jsonl` files
(`placer bench train --json`, one line per run).

    python3 tools/speed_table.py docs/runs/speed-2

Each placer cell is the range over the runs; PyTorch is its median
[min, max]; the ratio is placer's 2-worker range over PyTorch's median.

With `rounds-torch.jsonl`, `rounds-placer-gelu.jsonl` and
`rounds-placer-relu.jsonl` in the folder (interleaved rounds: PyTorch, then
placer with GELU, then with ReLU, each round back to back), it also prints
each form's ratio within a round, over the rounds.
"""

import json
import sys
from pathlib import Path

FORMS = [
    ("generator, literal edge attention", "generator_literal", "gen_train_edge_naive_t2"),
    ("generator, factored edge attention", "generator_factored", "gen_train_edge_factored_t2"),
    ("generator, plain attention", "generator_plain", "gen_train_plain_t2"),
    ("classifier, literal", "classifier_literal", "cls_train_edge_naive_t2"),
    ("classifier, factored", "classifier_factored", "cls_train_edge_factored_t2"),
    ("classifier, plain", "classifier_plain", "cls_train_plain_t2"),
]


def fmt(x):
    return f"{x:.1f}" if x < 100 else f"{x:.0f}"


def span(xs):
    return f"{fmt(min(xs))}–{fmt(max(xs))}"


def placer_rates(path):
    """{(field, workers): [samples/s per run]} of one bench-train file."""
    rates = {}
    for line in path.read_text().splitlines():
        for fig in json.loads(line)["by_workers"]:
            for _, field, _ in FORMS:
                if field in fig:
                    rates.setdefault((field, fig["workers"]), []).append(fig[field])
    return rates


def main():
    folder = Path(sys.argv[1])
    torch = {}
    for name in ("torch-generator.json", "torch-classifier.json"):
        torch.update(json.loads((folder / name).read_text())["figures"])
    runs = {p.stem: placer_rates(p) for p in sorted(folder.glob("bench-train*.jsonl"))}
    head = ["samples/s"]
    for stem in runs:
        head += [f"{stem}, 1 worker", f"{stem}, 2 workers"]
    head += ["PyTorch"] + [f"{stem} 2 workers / PyTorch" for stem in runs]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for label, field, key in FORMS:
        t = torch[key]["samples_per_s"]
        row = [label]
        for rates in runs.values():
            row += [span(rates[(field, 1)]), span(rates[(field, 2)])]
        row.append(f"{fmt(t['median'])} [{fmt(t['min'])}, {fmt(t['max'])}]")
        for rates in runs.values():
            two = rates[(field, 2)]
            row.append(f"{min(two) / t['median']:.2f}–{max(two) / t['median']:.2f}×")
        print("| " + " | ".join(row) + " |")
    if (folder / "rounds-torch.jsonl").exists():
        rounds(folder)


def rounds(folder):
    torch = [json.loads(l)["figures"] for l in (folder / "rounds-torch.jsonl").read_text().splitlines()]
    # Two PyTorch lines a round: the generator's figures, then the classifier's.
    torch = [dict(**torch[i], **torch[i + 1]) for i in range(0, len(torch) - 1, 2)]
    print()
    print("| samples/s, 2 workers / 2 threads | PyTorch by round | placer GELU / PyTorch | placer ReLU / PyTorch |")
    print("|---|---|---|---|")
    for label, field, key in FORMS:
        if key not in torch[0]:
            continue
        t = [r[key]["samples_per_s"]["median"] for r in torch]
        row = [label, ", ".join(fmt(x) for x in t)]
        for act in ("gelu", "relu"):
            lines = (folder / f"rounds-placer-{act}.jsonl").read_text().splitlines()
            mine = [json.loads(l)["by_workers"][0][field] for l in lines]
            ratios = [m / tt for m, tt in zip(mine, t)]
            row.append(f"{min(ratios):.2f}–{max(ratios):.2f}× (median {sorted(ratios)[len(ratios) // 2]:.2f}×)")
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
