"""`placer half-precision MODEL --out DIR` writes a model folder whose
checkpoints hold their weights in half precision (the shipped model's
form): it answers as the folder it came from, leaves out what only resumes
training, and refuses an existing --out or a folder that is no model in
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


def suggested(placer: Path, tmp: Path, pair: dict, model: Path) -> np.ndarray:
    scene = tmp / "scene.json"
    scene.write_text(json.dumps(pair["scene"]))
    out = tmp / "mask.npy"
    q = pair["query"]
    p = run(placer, "suggest", str(scene), "--object", q["category"], "--size", *map(str, q["size"]),
            "--resolution", str(pair["resolution"]), "--model", str(model), "--out", str(out))
    assert p.returncode == 0, p.stderr
    return np.load(out).astype(bool)


def test_a_half_precision_folder_answers_as_its_source(placer, tmp_path):
    source = tmp_path / "run"
    shutil.copytree(SHIPPED, source)
    # What a run keeps only to resume: left out of the copy.
    (source / "work" / "generator").mkdir(parents=True)
    (source / "work" / "generator" / "notes.txt").write_text("resume state")
    shutil.copy(source / "generator" / "model.bpk", source / "generator" / "optimizer.bpk")
    out = tmp_path / "half"
    p = run(placer, "half-precision", str(source), "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "6 checkpoints" in p.stdout, p.stdout
    assert not (out / "work").exists() and not (out / "generator" / "optimizer.bpk").exists()
    for part in ("generator", "classifier", "next-category", "voters/1", "voters/2", "voters/3"):
        assert (out / part / "config.json").read_bytes() == (source / part / "config.json").read_bytes()
        assert (out / part / "model.bpk").stat().st_size <= (source / part / "model.bpk").stat().st_size
    for f in ("categories.json", "vote.json", "sizes.json", "voters/SOURCES.md"):
        assert (out / f).read_bytes() == (source / f).read_bytes(), f
    pairs = sorted((REPO / "data/default/pairs/val").glob("*.json"))[:4]
    for f in pairs:
        pair = json.loads(f.read_text())
        assert (suggested(placer, tmp_path, pair, out) == suggested(placer, tmp_path, pair, source)).all(), f.name


def test_an_existing_out_or_a_folder_without_a_model_is_refused(placer, tmp_path):
    taken = tmp_path / "taken"
    taken.mkdir()
    inside = tmp_path / "model"
    shutil.copytree(SHIPPED, inside)
    for model, out, needle in [(SHIPPED, taken, "already exists"),
                               (tmp_path / "nothing", tmp_path / "new", "model folder not found"),
                               (inside, inside / "voters" / "half", "inside the model folder"),
                               (inside, inside / "new" / "deeper", "inside the model folder")]:
        p = run(placer, "half-precision", str(model), "--out", str(out))
        lines = [l for l in p.stderr.splitlines() if l.strip()]
        assert p.returncode == 2 and len(lines) == 1 and needle in lines[0], p.stderr
        assert "panicked" not in p.stderr
    assert not (tmp_path / "new").exists() and not (inside / "voters" / "half").exists()
    assert not (inside / "new").exists()
    assert not [x for x in tmp_path.iterdir() if x.name.startswith(".placer-")]
