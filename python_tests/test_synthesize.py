"""`placer synthesize` and `placer eval-synth` with the shipped model, as a
user runs them: seeded, the floor's objects kept first, every placed piece
valid by the independent NumPy validity (no collision, inside the floor),
degenerate floors noted rather than refused, bad input refused on one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import reference_executor as R
import reference_validity as V
from _paths import REPO
from test_cli_data import assert_one_line_error, run

BEDROOM = REPO / "fixtures/scenes/rect-bedroom.json"


def read_rooms(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def synthesize(placer, tmp_path, floor: Path, *extra: str, name: str = "out.jsonl") -> tuple[list[dict], str]:
    out = tmp_path / name
    p = run(placer, "synthesize", str(floor), "--out", str(out), *extra)
    assert p.returncode == 0, p.stderr
    return read_rooms(out), p.stderr


def test_same_seed_same_rooms_and_the_floor_comes_first(placer, tmp_path):
    floor = json.loads(BEDROOM.read_text())
    a, _ = synthesize(placer, tmp_path, BEDROOM, "--count", "3", "--seed", "4", name="a.jsonl")
    b, _ = synthesize(placer, tmp_path, BEDROOM, "--count", "3", "--seed", "4", name="b.jsonl")
    c, _ = synthesize(placer, tmp_path, BEDROOM, "--count", "3", "--seed", "5", name="c.jsonl")
    assert a == b
    assert a != c
    assert [r["id"] for r in a] == [f"{floor['id']}-synth-{k}" for k in range(3)]
    for r in a:
        assert r["format"] == "placer-scene/1" and r["room_type"] == "bedroom"
        assert r["floor"] == floor["floor"]
        assert r["objects"][: len(floor["objects"])] == floor["objects"]
        assert all(o["category"] != "door" for o in r["objects"][len(floor["objects"]):])


def test_every_placed_piece_is_valid_by_the_reference(placer, tmp_path, categories):
    rooms, _ = synthesize(placer, tmp_path, BEDROOM, "--clear-furniture", "--count", "4", "--seed", "1")
    placed = 0
    for room in rooms:
        assert room["objects"][0]["category"] == "door"
        for i, o in enumerate(room["objects"]):
            if o["category"] == "door":
                continue
            rest = dict(room, objects=room["objects"][:i] + room["objects"][i + 1 :])
            scene = R.load_scene(rest, categories)
            grid = R.make_grid(scene)
            valid = V.validity(scene, o["size"], grid, category=o["category"])
            j = int(np.argmin(np.abs(grid.xc - o["position"][0])))
            row = int(np.argmin(np.abs(grid.yc - o["position"][1])))
            assert valid[R.snap_k(o["heading"]), row, j], (room["id"], o)
            placed += 1
    assert placed >= 8, placed


def test_png_dir_draws_every_room(placer, tmp_path):
    pictures = tmp_path / "pictures"
    rooms, _ = synthesize(placer, tmp_path, BEDROOM, "--count", "2", "--png-dir", str(pictures))
    for r in rooms:
        assert (pictures / f"{r['id']}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_floor_too_small_gets_an_empty_room_and_a_note(placer, tmp_path):
    closet = tmp_path / "closet.json"
    closet.write_text(json.dumps({
        "format": "placer-scene/1", "id": "closet", "room_type": "bedroom",
        "floor": [[0, 0], [0.4, 0], [0.4, 0.4], [0, 0.4]], "objects": [],
    }))
    rooms, stderr = synthesize(placer, tmp_path, closet)
    assert len(rooms) == 1 and rooms[0]["objects"] == []
    assert "nothing fits on this floor" in stderr


def test_eval_synth_reports_every_check(placer, tmp_path):
    real = tmp_path / "real.jsonl"
    lines = (REPO / "data/default/scenes/val.jsonl").read_text().splitlines()[:12]
    real.write_text("\n".join(lines) + "\n")
    rooms, _ = synthesize(placer, tmp_path, real, "--clear-furniture", "--count", "2")
    assert len(rooms) == 24
    p = run(placer, "eval-synth", str(tmp_path / "out.jsonl"), "--against", str(real), "--json")
    assert p.returncode == 0, p.stderr
    checks = json.loads(p.stdout)
    assert checks["all"]["synthesized_rooms"] == 24 and checks["all"]["reference_rooms"] == 12
    assert checks["all"]["collision_rate"] == 0.0
    assert checks["all"]["category_kl"] >= 0.0
    assert 0.0 <= checks["scene_classifier"]["accuracy"] <= 1.0
    assert "not computed" in checks["fid"]


def test_bad_synthesis_input_is_refused_on_one_line(placer, tmp_path):
    out = tmp_path / "out.jsonl"
    p = run(placer, "synthesize", str(BEDROOM), "--room-type", "garage", "--out", str(out))
    assert_one_line_error(p, "garage", "bedroom")
    p = run(placer, "synthesize", str(BEDROOM), "--count", "0", "--out", str(out))
    assert_one_line_error(p, "--count")
    p = run(placer, "synthesize", str(BEDROOM), "--out", str(BEDROOM))
    assert_one_line_error(p)
    p = run(placer, "synthesize", str(BEDROOM), "--out", str(out), "--png-dir", str(BEDROOM))
    assert_one_line_error(p, "--png-dir", "not a folder")
    huge = tmp_path / "huge.json"
    huge.write_text(json.dumps({
        "format": "placer-scene/1", "id": "huge", "room_type": "bedroom",
        "floor": [[0, 0], [900, 0], [900, 900], [0, 900]], "objects": [],
    }))
    p = run(placer, "synthesize", str(huge), "--out", str(out))
    assert_one_line_error(p, "exceeds the limit")
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "categories.json").write_text((REPO / "models/default/categories.json").read_text())
    p = run(placer, "synthesize", str(BEDROOM), "--model", str(bare), "--out", str(out))
    assert_one_line_error(p)
    assert not out.exists()


def test_train_synth_adds_what_synthesis_needs_to_a_model_folder(placer, tmp_path):
    from test_cli_data import make_dataset

    data = make_dataset(tmp_path)
    model = tmp_path / "model"
    model.mkdir()
    for part in ["generator", "classifier"]:
        (model / part).mkdir()
        for f in (REPO / "models/default" / part).iterdir():
            (model / part / f.name).write_bytes(f.read_bytes())
    (model / "categories.json").write_text((REPO / "models/default/categories.json").read_text())
    p = run(placer, "synthesize", str(BEDROOM), "--model", str(model), "--out", str(tmp_path / "x.jsonl"))
    assert_one_line_error(p, "next-category", "train-synth")
    p = run(placer, "train-synth", "--data", str(data), "--out", str(model), "--epochs", "1", "--d-model", "16")
    assert p.returncode == 0, p.stderr
    config = json.loads((model / "next-category/config.json").read_text())
    assert config["kind"] == "scene-model" and config["model"]["d_model"] == 16
    sizes = json.loads((model / "sizes.json").read_text())
    assert sizes["format"] == "placer-sizes/1"
    rooms, _ = synthesize(placer, tmp_path, BEDROOM, "--model", str(model), "--clear-furniture")
    assert len(rooms) == 1
    p = run(placer, "train-synth", "--data", str(data), "--out", str(model), "--d-model", "6")
    assert_one_line_error(p, "--d-model")


def test_eval_synth_says_where_pieces_stand_and_the_reference_agrees(placer, tmp_path, categories):
    """`eval-synth`'s stands: rooms against themselves stand alike; a
    nightstand moved off its bed no longer stands as the real one does. The
    stand's leaves, bound to the bed and to some wall, hold the piece in the
    independent NumPy executor; with the wall alone, more cells."""
    room = json.loads(BEDROOM.read_text())
    same = tmp_path / "same.jsonl"
    same.write_text((json.dumps(room) + "\n") * 2)
    p = run(placer, "eval-synth", str(same), "--against", str(same), "--json")
    assert p.returncode == 0, p.stderr
    stands = {s["category"]: s for s in json.loads(p.stdout)["stands"]}
    night = stands["nightstand"]
    assert night["total_variation"] == 0.0 and night["synthesized_usual"] == 1.0
    assert night["top_stand"] == "attach(double_bed,right) & attach(wall,up)"
    i = next(k for k, o in enumerate(room["objects"]) if o["category"] == "nightstand")
    bed = next(k for k, o in enumerate(room["objects"]) if o["category"] == "double_bed")
    moved = json.loads(json.dumps(room))
    moved["objects"][i]["position"] = [3.6, 0.6]
    away = tmp_path / "away.jsonl"
    away.write_text(json.dumps(moved) + "\n")
    p = run(placer, "eval-synth", str(away), "--against", str(same), "--json")
    night = next(s for s in json.loads(p.stdout)["stands"] if s["category"] == "nightstand")
    assert night["synthesized_usual"] == 0.0 and night["total_variation"] == 1.0

    o = room["objects"][i]
    rest = dict(room, objects=room["objects"][:i] + room["objects"][i + 1:])
    scene = R.load_scene(rest, categories)
    grid = R.make_grid(scene)
    at = (R.snap_k(o["heading"]), int(np.argmin(np.abs(grid.yc - o["position"][1]))),
          int(np.argmin(np.abs(grid.xc - o["position"][0]))))
    b = bed if bed < i else bed - 1
    holding = []
    for w in range(len(room["floor"])):
        mask = R.execute(rest, f"and(attach(obj{b},right),attach(wall{w},up))", o["size"], categories,
                         category="nightstand")
        if mask[at]:
            wall_alone = R.execute(rest, f"attach(wall{w},up)", o["size"], categories, category="nightstand")
            holding.append(int(wall_alone.sum()) > int(mask.sum()))
    assert holding and all(holding), holding
