"""The Python package (`crates/placer-py`, `import placer`) against the
binary: the same programs and masks for the fixture scenes, scenes given as
dicts, JSON text or paths, a model folder loaded once and reused, and bad
input raised as `placer.PlacerError` with the command line's message.

scripts/test.sh builds the package into .venv (maturin develop)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import placer as P
from _paths import REPO
from test_cli_data import run

SCENES = sorted((REPO / "fixtures/scenes").glob("*.json"))
CATEGORIES = ["nightstand", "armchair", "dining_chair"]


def cli_message(p) -> str:
    assert p.returncode == 2, p.stderr
    return p.stderr.strip().removeprefix("placer: error: ")


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
@pytest.mark.parametrize("category", CATEGORIES)
def test_suggest_gives_the_cli_program_and_mask(placer, tmp_path, scene, category):
    out = tmp_path / "m.npy"
    p = run(placer, "suggest", str(scene), "--object", category, "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    s = P.suggest(scene, category)
    assert s.program == json.loads(p.stdout)["program"]
    cli = np.load(out)
    assert s.mask.dtype == np.bool_ and s.mask.shape == cli.shape
    assert np.array_equal(s.mask, cli.astype(bool))
    assert len(s.placements) == int(cli.sum())


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_execute_gives_the_cli_mask_and_placements_are_its_cells(placer, tmp_path, scene):
    program = "or(attach(wall0,up),near(obj0))"
    out = tmp_path / "m.npy"
    p = run(placer, "exec", str(scene), "--object", "armchair", "--size", "0.8", "0.7",
            "--program", program, "--out", str(out))
    assert p.returncode == 0, p.stderr
    e = P.execute(scene, program, "armchair", size=(0.8, 0.7))
    assert np.array_equal(e.mask, np.load(out).astype(bool))
    g = e.grid
    cells = {(round((x - g["xmin"]) / g["resolution"] - 0.5), round((y - g["ymin"]) / g["resolution"] - 0.5),
              int(h) // 90) for x, y, h in e.placements}
    assert cells == {(j, i, k) for k, i, j in zip(*np.nonzero(e.mask))}


def test_a_scene_as_dict_text_or_path_and_a_reused_model_agree():
    path = REPO / "fixtures/scenes/rect-bedroom.json"
    text = path.read_text()
    model = P.Model.load(REPO / "models/default")
    answers = [P.suggest(path, "nightstand"), P.suggest(str(path), "nightstand"),
               P.suggest(text, "nightstand"), P.suggest(json.loads(text), "nightstand"),
               P.suggest(json.loads(text), "nightstand", model=model)]
    for a in answers[1:]:
        assert a.program == answers[0].program
        assert np.array_equal(a.mask, answers[0].mask)
    assert "models/default" in repr(model)


def test_bad_input_raises_placer_error_with_the_cli_message(placer, tmp_path):
    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "placer-scene/1", "floor": [[0, 0], [1, 0]]}')
    cases = [
        (lambda: P.suggest(scene, "spaceship"), ["suggest", str(scene), "--object", "spaceship"]),
        (lambda: P.suggest(broken, "nightstand"), ["suggest", str(broken), "--object", "nightstand"]),
        (lambda: P.suggest(tmp_path / "missing.json", "nightstand"),
         ["suggest", str(tmp_path / "missing.json"), "--object", "nightstand"]),
        (lambda: P.execute(scene, "align(obj99)", "nightstand"),
         ["exec", str(scene), "--object", "nightstand", "--program", "align(obj99)"]),
    ]
    for call, args in cases:
        with pytest.raises(P.PlacerError) as e:
            call()
        assert isinstance(e.value, ValueError)
        assert str(e.value) == cli_message(run(placer, *args))
    with pytest.raises(P.PlacerError, match="program"):
        P.execute(scene, "and(attach(wall0,up)", "nightstand")
    with pytest.raises(P.PlacerError, match="scene"):
        P.suggest(12, "nightstand")
    with pytest.raises(P.PlacerError, match="model"):
        P.Model.load(tmp_path / "no-model")


def test_the_cli_npy_is_numpy_s_own_bytes(placer, tmp_path):
    """Why the hand-written .npy writer stays (ndarray-npy's header differs
    from NumPy's by the `, ` NumPy puts after the shape): the files placer
    writes are byte for byte what numpy.save writes for the same array."""
    import io
    out = tmp_path / "m.npy"
    p = run(placer, "suggest", str(SCENES[0]), "--object", "nightstand", "--out", str(out))
    assert p.returncode == 0, p.stderr
    buffer = io.BytesIO()
    np.save(buffer, P.suggest(SCENES[0], "nightstand").mask.astype(np.uint8))
    assert buffer.getvalue() == out.read_bytes()


def test_hostile_arguments_and_model_configs_raise_placer_error(tmp_path):
    import shutil

    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    with pytest.raises(P.PlacerError, match="size"):
        P.suggest(scene, "nightstand", size=(10**400, 1))
    with pytest.raises(P.PlacerError, match="size"):
        P.execute(scene, "attach(wall0,up)", "nightstand", size=("wide", 1))
    deep: dict = {}
    d = deep
    for _ in range(100_000):
        d["x"] = {}
        d = d["x"]
    with pytest.raises(P.PlacerError, match="scene"):
        P.suggest(deep, "nightstand")
    for part, field, value, needle in [("classifier", "d_model", 2**40, "d_model"),
                                       ("generator", "n_heads", 3, "n_heads")]:
        model = tmp_path / f"model-{part}"
        shutil.copytree(REPO / "models/default", model)
        path = model / part / "config.json"
        config = json.loads(path.read_text())
        config["model"][field] = value
        path.write_text(json.dumps(config))
        with pytest.raises(P.PlacerError, match=needle):
            P.Model.load(model)


def test_placements_are_an_array_made_on_request(tmp_path):
    import subprocess
    import sys

    small = P.execute(REPO / "fixtures/scenes/rect-bedroom.json", "attach(wall0,up)", "nightstand")
    p = small.placements
    assert isinstance(p, np.ndarray) and p.dtype == np.float64 and p.shape == (len(small), 3)
    # The largest floor, a mask of 16.7 million placements: executing it
    # holds the mask, not the placements (24 bytes each, 400 MB).
    probe = """
import resource, time, placer
floor = [[0, 0], [204.8, 0], [204.8, 204.8], [0, 204.8]]
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.monotonic()
e = placer.execute({"format": "placer-scene/1", "floor": floor, "objects": []}, "align(wall0)", "nightstand")
print(len(e), time.monotonic() - start, (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024)
"""
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    n, seconds, grown_mib = out.stdout.split()
    assert int(n) > 16_000_000
    assert float(seconds) < 10, seconds
    assert float(grown_mib) < 250, grown_mib
