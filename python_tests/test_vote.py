"""The shipped model's generators vote (models/default/vote.json,
voters/): what `suggest` answers is, cell for cell, the cells at least
`need` of the voters' own masks set (for the categories `sampled` names,
those and what the voters draw besides), and the program it prints
executes to that mask; a vote file the voters cannot meet is refused in
one line."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np

from _paths import REPO

SHIPPED = REPO / "models/default"


def run(placer: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(placer), *args], capture_output=True, text=True, timeout=120)


def voters() -> list[Path]:
    found = [SHIPPED / "generator"]
    i = 1
    while (SHIPPED / "voters" / str(i)).is_dir():
        found.append(SHIPPED / "voters" / str(i))
        i += 1
    return found


def one_voter_folder(tmp: Path, generator: Path, i: int) -> Path:
    d = tmp / f"voter{i}"
    (d / "generator").mkdir(parents=True)
    shutil.copy(SHIPPED / "categories.json", d / "categories.json")
    for f in ("config.json", "model.bpk"):
        shutil.copy(generator / f, d / "generator" / f)
    return d


def suggest(placer: Path, tmp: Path, pair: dict, model: Path | None, name: str) -> tuple[np.ndarray, str]:
    scene = tmp / "scene.json"
    scene.write_text(json.dumps(pair["scene"]))
    out = tmp / f"{name}.npy"
    q = pair["query"]
    args = ["suggest", str(scene), "--object", q["category"], "--size", *map(str, q["size"]),
            "--resolution", str(pair["resolution"]), "--out", str(out), "--json"]
    if model is not None:
        args += ["--model", str(model)]
    p = run(placer, *args)
    assert p.returncode == 0, p.stderr
    return np.load(out).astype(bool), json.loads(p.stdout)["program"]


def exec_mask(placer: Path, tmp: Path, pair: dict, program: str) -> np.ndarray:
    scene = tmp / "scene.json"
    scene.write_text(json.dumps(pair["scene"]))
    again = tmp / "again.npy"
    q = pair["query"]
    e = run(placer, "exec", str(scene), "--object", q["category"], "--size", *map(str, q["size"]),
            "--resolution", str(pair["resolution"]), "--program", program, "--out", str(again))
    assert e.returncode == 0, e.stderr
    return np.load(again).astype(bool)


def test_the_shipped_answer_is_the_vote_of_its_generators(placer, tmp_path):
    vote = json.loads((SHIPPED / "vote.json").read_text())
    need = vote["need"]
    sampled = set(vote.get("sampled", {}).get("categories", []))
    gens = voters()
    assert 1 <= need <= len(gens) and len(gens) > 1
    folders = [one_voter_folder(tmp_path, g, i) for i, g in enumerate(gens)]
    pairs_dir = REPO / "data/default/pairs/val"
    disagreed = 0
    pairs = [json.loads(f.read_text()) for f in sorted(pairs_dir.glob("*.json"))]
    plain = [p for p in pairs if p["query"]["category"] not in sampled][:8]
    for pair in plain:
        own = [suggest(placer, tmp_path, pair, d, d.name)[0] for d in folders]
        shipped, program = suggest(placer, tmp_path, pair, None, "shipped")
        want = np.sum(own, axis=0) >= need
        assert (shipped == want).all(), pair["id"]
        disagreed += any((m != own[0]).any() for m in own)
        assert (exec_mask(placer, tmp_path, pair, program) == shipped).all(), program
    assert disagreed > 0, "the voters agree everywhere: the vote was not tested"


def test_a_sampled_category_adds_what_the_voters_draw_to_their_vote(placer, tmp_path):
    vote = json.loads((SHIPPED / "vote.json").read_text())
    sampled = set(vote["sampled"]["categories"])
    folders = [one_voter_folder(tmp_path, g, i) for i, g in enumerate(voters())]
    pairs_dir = REPO / "data/default/pairs/val"
    pairs = [json.loads(f.read_text()) for f in sorted(pairs_dir.glob("*.json"))]
    chosen = [p for p in pairs if p["query"]["category"] in sampled][:3]
    assert chosen, "no val pair of a sampled category"
    grew = 0
    for pair in chosen:
        own = [suggest(placer, tmp_path, pair, d, d.name)[0] for d in folders]
        shipped, program = suggest(placer, tmp_path, pair, None, "shipped")
        again, program_again = suggest(placer, tmp_path, pair, None, "shipped-again")
        assert program == program_again and (shipped == again).all(), "drawing is not seeded"
        vote_mask = np.sum(own, axis=0) >= vote["need"]
        assert (shipped >= vote_mask).all(), pair["id"]
        grew += int(shipped.sum() > vote_mask.sum())
        assert (exec_mask(placer, tmp_path, pair, program) == shipped).all(), program
    assert grew > 0, "the draws never added a cell: the rule was not tested"


def test_a_vote_the_voters_cannot_meet_is_refused(placer, tmp_path):
    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    for name, vote, keep_voters in [
        ("too-many", {"format": "placer-vote/1", "need": 9}, True),
        ("no-voters", {"format": "placer-vote/1", "need": 2}, False),
        ("bad-format", {"format": "placer-vote/9", "need": 1}, True),
    ]:
        d = tmp_path / name
        ignore = None if keep_voters else shutil.ignore_patterns("voters")
        shutil.copytree(SHIPPED, d, ignore=ignore)
        (d / "vote.json").write_text(json.dumps(vote))
        out = tmp_path / f"{name}.npy"
        p = run(placer, "suggest", str(scene), "--object", "nightstand", "--model", str(d), "--out", str(out))
        assert p.returncode == 2, (name, p.stderr)
        lines = [l for l in p.stderr.splitlines() if l.strip()]
        assert len(lines) == 1 and "vote.json" in lines[0] and "panicked" not in p.stderr, (name, p.stderr)
        assert not out.exists()
