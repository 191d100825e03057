"""`placer import` on the hand-written fixtures of fixtures/import, as a user
runs it: every format gives placer-scene/1 rooms that the other commands
read (suggest, eval --leave-one-out, extract on a folder of them), and bad
input is refused on one line without an output file."""

from __future__ import annotations

import json
import subprocess
import zipfile
from pathlib import Path

import pytest

from _paths import REPO
from test_cli_data import assert_one_line_error, run

FIXTURES = REPO / "fixtures" / "import"


def make_sh3d(tmp_path: Path, xml: str | None = None, name: str = "home.sh3d") -> Path:
    p = tmp_path / name
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("Home", b"java serialized")
        if xml is not None:
            z.writestr("Home.xml", xml)
    return p


def imports(tmp_path: Path) -> dict[str, list[str]]:
    """(format, input, extra args, expected room count) of every fixture."""
    return {
        "procthor": ["procthor", str(FIXTURES / "procthor-house.json"), "--assets", str(FIXTURES / "procthor-assets.json")],
        "3dfront": ["3dfront", str(FIXTURES / "3dfront-house.json"), "--models", str(FIXTURES / "3dfront-model-info.json")],
        "sh3d": ["sh3d", str(make_sh3d(tmp_path, (FIXTURES / "sh3d-home.xml").read_text()))],
    }


ROOMS = {"procthor": 3, "3dfront": 1, "sh3d": 2}


def read_rooms(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def do_import(placer, tmp_path, fmt: str) -> tuple[Path, list[dict], str]:
    out = tmp_path / f"{fmt}.jsonl"
    p = run(placer, "import", *imports(tmp_path)[fmt], "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "panicked" not in p.stderr
    return out, read_rooms(out), p.stderr


@pytest.mark.parametrize("fmt", ["procthor", "3dfront", "sh3d"])
def test_import_feeds_suggest_and_leave_one_out(placer, tmp_path, fmt):
    out, rooms, _ = do_import(placer, tmp_path, fmt)
    assert len(rooms) == ROOMS[fmt]
    for r in rooms:
        assert r["format"] == "placer-scene/1"
        assert r["id"].split("-")[0] in {"procthor", "3dfront", "home"}
        assert len(r["floor"]) >= 3 and r["floor"][0] != r["floor"][-1]
        xs, ys = zip(*r["floor"])
        area = sum(xs[i] * ys[(i + 1) % len(xs)] - xs[(i + 1) % len(xs)] * ys[i] for i in range(len(xs))) / 2
        assert area > 0, "counter-clockwise"
    bedroom = next(r for r in rooms if r["room_type"] == "bedroom")
    assert any(o["category"] == "door" for o in bedroom["objects"])
    assert any(o["category"] == "double_bed" for o in bedroom["objects"])
    scene = tmp_path / "bedroom.json"
    scene.write_text(json.dumps(bedroom))
    p = run(placer, "suggest", str(scene), "--object", "nightstand", "--json")
    assert p.returncode == 0, p.stderr
    answer = json.loads(p.stdout)
    assert "program" in json.dumps(answer)
    p = run(placer, "eval", "--leave-one-out", str(out), "--predictor", "free", "--json")
    assert p.returncode == 0, p.stderr
    json.loads(p.stdout)


def test_a_folder_of_imported_rooms_is_a_dataset(placer, tmp_path):
    data = tmp_path / "imported"
    data.mkdir()
    for fmt in ROOMS:
        out, _, _ = do_import(placer, tmp_path, fmt)
        (data / out.name).write_text(out.read_text())
    p = run(placer, "extract", "--data", str(data), "--out", str(tmp_path / "naive.jsonl"), "--json")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "naive.jsonl").read_text().strip()
    # Single placements are enough to train on (the paper's point): a
    # bootstrap of one short iteration 0 (and the synthesis models), then
    # the trained folder suggests for an imported room.
    model = tmp_path / "model"
    p = subprocess.run([str(placer), "bootstrap", "--data", str(data), "--iters", "0", "--epochs", "1",
                        "--out", str(model)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    bedroom = next(r for r in read_rooms(data / "procthor.jsonl") if r["room_type"] == "bedroom")
    scene = tmp_path / "bedroom.json"
    scene.write_text(json.dumps(bedroom))
    p = run(placer, "suggest", str(scene), "--object", "nightstand", "--model", str(model))
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("program: ")


def test_notes_for_what_is_left_out(placer, tmp_path):
    _, _, stderr = do_import(placer, tmp_path, "3dfront")
    lines = stderr.splitlines()
    assert "placer: note: skipped 3dfront-house-kitchen-3: no Floor mesh outline" in lines
    assert any(l.startswith("placer: note:") and "no bbox" in l for l in lines)


def test_malformed_inputs_are_one_line_errors(placer, tmp_path):
    out = tmp_path / "out.jsonl"
    house = json.loads((FIXTURES / "procthor-house.json").read_text())
    del house["rooms"][1]["floorPolygon"]
    bad = tmp_path / "house.json"
    bad.write_text(json.dumps(house))
    p = run(placer, "import", "procthor", str(bad), "--out", str(out))
    assert_one_line_error(p, "house.json", "rooms[1].floorPolygon", "missing")
    house = json.loads((FIXTURES / "procthor-house.json").read_text())
    house["rooms"][0]["floorPolygon"][2]["x"] = "abc"
    bad.write_text(json.dumps(house))
    p = run(placer, "import", "procthor", str(bad), "--out", str(out))
    assert_one_line_error(p, "house.json", "rooms[0].floorPolygon[2].x", "expected a number")
    text = (FIXTURES / "3dfront-house.json").read_text()
    bad.write_text(text[: len(text) // 3])
    p = run(placer, "import", "3dfront", str(bad), "--out", str(out))
    assert_one_line_error(p, "house.json", "not valid JSON")
    p = run(placer, "import", "sh3d", str(make_sh3d(tmp_path, None, "old.sh3d")), "--out", str(out))
    assert_one_line_error(p, "old.sh3d", "no Home.xml")
    p = run(placer, "import", "sh3d", str(make_sh3d(tmp_path, "<home><room name='a'><point x='1' y='q'/></room></home>", "q.sh3d")), "--out", str(out))
    assert_one_line_error(p, "q.sh3d", "room[0].point[0].y", "expected a number")
    p = run(placer, "import", "procthor", str(FIXTURES / "procthor-house.json"), "--models", str(FIXTURES / "3dfront-model-info.json"), "--out", str(out))
    assert_one_line_error(p, "--models")
    assert not out.exists()


def test_the_output_never_overwrites_an_input(placer, tmp_path):
    house = tmp_path / "house.json"
    house.write_text((FIXTURES / "procthor-house.json").read_text())
    assets = tmp_path / "assets.json"
    assets.write_text((FIXTURES / "procthor-assets.json").read_text())
    before = assets.read_text()
    for target in (house, assets):
        p = run(placer, "import", "procthor", str(house), "--assets", str(assets), "--out", str(target))
        assert_one_line_error(p, "is an input")
    assert assets.read_text() == before


REAL = Path(__file__).resolve().parent.parent / "crates/placer-import/tests/fixtures/real"


def test_a_real_sweet_home_3d_example_home(placer, tmp_path):
    """One of Sweet Home 3D's own example homes (a bare Home.xml, as the
    project publishes them) imports room by room, and every piece's own spot
    is free: the free predictor finds nearly every piece where the file put
    it (a piece whose spot collides or leaves its floor means wrong
    geometry)."""
    out = tmp_path / "studio.jsonl"
    p = subprocess.run([str(placer), "import", "sh3d", str(REAL / "sh3d/Studio.xml"), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    rooms = read_rooms(out)
    assert len(rooms) == 5
    assert sum(len(r["objects"]) for r in rooms) >= 20
    p = subprocess.run([str(placer), "eval", "--leave-one-out", str(out), "--predictor", "free", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    report = json.loads(p.stdout)
    # 11 of its 12 placeable pieces; the miss (the kitchen's stool, 18 cm
    # into the next room of the open plan) is the known gap of the
    # format's geometry (docs/results.md, Import on real files).
    assert report["hit"] >= 0.9, report
    # A file that is neither a zip nor XML is refused in one line.
    bad = tmp_path / "bad.sh3d"
    bad.write_bytes(b"\x00\x01 not a home")
    p = subprocess.run([str(placer), "import", "sh3d", str(bad), "--out", str(tmp_path / "b.jsonl")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "neither a .sh3d (zip) file nor a Home.xml" in p.stderr, p.stderr


SH3D_HOMES = ["1BedroomApartmentWithRoundWall", "2BedroomApartment", "2BedroomApartmentWithBowWindow",
              "2BedroomHouseWithBasement", "3BedroomApartment", "3BedroomHouseWithAttic",
              "3BedroomHouseWithMezzanine", "4BedroomHouse", "Studio"]


def test_the_nine_sweet_home_3d_example_homes(placer, tmp_path):
    """All nine example homes (CC-BY 3.0), all rooms in one file, then
    leave-one-out with the free predictor, as docs/results.md measures it:
    at least 0.88 of the placeable pieces are found where the files put
    them (the level of the hand-converted rooms of real-v1)."""
    lines = []
    for home in SH3D_HOMES:
        out = tmp_path / f"{home}.jsonl"
        p = subprocess.run([str(placer), "import", "sh3d", str(REAL / f"sh3d/{home}.xml"), "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        lines += out.read_text().splitlines()
    every = tmp_path / "sh3d.jsonl"
    every.write_text("\n".join(lines) + "\n")
    p = subprocess.run([str(placer), "eval", "--leave-one-out", str(every), "--predictor", "free", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    report = json.loads(p.stdout)
    assert report["scenes"] == 83 and report["objects"] == 304, report
    assert report["hit"] >= 0.88, report
    # The shipped model, with tucking and without: these homes tuck their
    # dining chairs, which world-v1 never does, and the answer follows the
    # room (docs/results.md, "Tucking as the room does it").
    chairs = {}
    for flags in ([], ["--no-tuck"]):
        p = subprocess.run([str(placer), "eval", "--leave-one-out", str(every), "--json", *flags],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
        chairs[bool(flags)] = json.loads(p.stdout)["per_category"]["dining_chair"]
    assert chairs[False][0] == chairs[True][0] == 35, chairs
    assert chairs[False][1] >= 0.8 and chairs[True][1] <= 0.2, chairs
