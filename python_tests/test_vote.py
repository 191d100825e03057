"""The shipped model's generators vote (models/default/vote.json,
voters/): what `suggest` answers is, cell for cell, the cells at least
`need` of the voters' own masks set, and the program it prints executes to
that mask; a vote file the voters cannot meet is refused in one line.
The templates the shipped answer is then joined with are
test_templates.py's: here the shipped folder is read without them."""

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


def test_the_shipped_answer_is_the_vote_of_its_generators(placer, tmp_path):
    need = json.loads((SHIPPED / "vote.json").read_text())["need"]
    gens = voters()
    assert 1 <= need <= len(gens) and len(gens) > 1
    folders = [one_voter_folder(tmp_path, g, i) for i, g in enumerate(gens)]
    voting = tmp_path / "voting"
    shutil.copytree(SHIPPED, voting, ignore=shutil.ignore_patterns("templates.json"))
    pairs_dir = REPO / "data/default/pairs/val"
    disagreed = 0
    for f in sorted(pairs_dir.glob("*.json"))[:8]:
        pair = json.loads(f.read_text())
        own = [suggest(placer, tmp_path, pair, d, d.name)[0] for d in folders]
        shipped, program = suggest(placer, tmp_path, pair, voting, "shipped")
        want = np.sum(own, axis=0) >= need
        assert (shipped == want).all(), f.name
        disagreed += any((m != own[0]).any() for m in own)
        scene = tmp_path / "scene.json"
        again = tmp_path / "again.npy"
        q = pair["query"]
        e = run(placer, "exec", str(scene), "--object", q["category"], "--size", *map(str, q["size"]),
                "--resolution", str(pair["resolution"]), "--program", program, "--out", str(again))
        assert e.returncode == 0, e.stderr
        assert (np.load(again).astype(bool) == shipped).all(), program
    assert disagreed > 0, "the voters agree everywhere: the vote was not tested"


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
