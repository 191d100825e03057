"""The Rust executor (`placer exec`, `placer exec-batch`) against the NumPy
reference of docs/dsl.md: masks must be bit-identical; bad input must exit 2
with one line on stderr and no output file."""

from __future__ import annotations

import json
import math
import random
import subprocess
from pathlib import Path

import numpy as np
import pytest

import reference_executor as R
from conftest import load_mask, mask_diff, run_placer

PROGRAMS_PER_VAL_PAIR = 12  # x 100 pairs = 1,200 programs
PROGRAMS_PER_FIXTURE_QUERY = 40
FIXTURE_QUERIES = (("nightstand", (0.5, 0.42)), ("desk", (1.2, 0.6)), ("dining_chair", (0.45, 0.5)))
MAX_REPORTED = 15


# --------------------------------------------------------------------------
# helpers


def reference_mask(scene_dict, size, program, categories, category, resolution=0.05, cache=None, key=None):
    sc = R.load_scene(scene_dict, categories)
    grid = R.make_grid(sc, resolution)
    valid = None
    if cache is not None:
        if key not in cache:
            cache[key] = R.validity(sc, R.check_size(size), grid, category=category)
        valid = cache[key]
    return R.execute(sc, program, size, categories, resolution, category=category, valid=valid), grid


def describe(where, program, diff, grid=None, k_i_j=None):
    s = f"scene {where}: program {program}: {diff}"
    if grid is not None and k_i_j is not None:
        k, i, j = k_i_j
        s += f" (cell centre x={float(grid.xc[j])!r}, y={float(grid.yc[i])!r})"
    return s


def first_cell(got, want):
    if got.shape != want.shape:
        return None
    d = np.argwhere(got != want)
    return tuple(int(v) for v in d[0]) if d.size else None


def run_batch(placer, tmp_path, jobs):
    """jobs: list of dicts (id, scene, object, size, program); returns {id: mask}."""
    jobs_file = tmp_path / "jobs.jsonl"
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    with open(jobs_file, "w", encoding="utf-8") as f:
        for j in jobs:
            f.write(json.dumps(j) + "\n")
    r = run_placer(placer, "exec-batch", "--jobs", jobs_file, "--out-dir", out_dir, timeout=600)
    assert r.returncode == 0, f"exec-batch exited {r.returncode}: {r.stderr.strip()}"
    masks = {}
    for j in jobs:
        p = out_dir / f"{j['id']}.npy"
        assert p.exists(), f"exec-batch wrote no {p.name} (program {j['program']})"
        masks[j["id"]] = load_mask(p)
    return masks


def compare_all(jobs, masks, expected):
    bad = []
    for j in jobs:
        want, grid = expected[j["id"]]
        got = masks[j["id"]]
        d = mask_diff(got, want)
        if d:
            bad.append(describe(j["_where"], j["program"], d, grid, first_cell(got, want)))
    if bad:
        msg = "\n".join(bad[:MAX_REPORTED])
        pytest.fail(f"{len(bad)} of {len(jobs)} masks differ from the reference:\n{msg}")


# --------------------------------------------------------------------------
# the reference alone (no binary needed)


def test_reference_validity_keeps_every_ground_truth_cell(val_pairs, categories):
    missing = []
    for p in val_pairs:
        gt = np.load(Path(p["_path"]).with_suffix(".npy")).astype(bool)
        sc = R.load_scene(p["scene"], categories)
        grid = R.make_grid(sc, p["resolution"])
        assert gt.shape == (4, grid.H, grid.W), p["id"]
        v = R.validity(sc, R.check_size(p["query"]["size"]), grid, category=p["query"]["category"])
        n = int((gt & ~v).sum())
        if n:
            missing.append(f"{p['id']}: {n}")
    assert not missing, "ground-truth cells outside validity: " + ", ".join(missing)


def test_reference_printer_parser_roundtrip(val_pairs, categories):
    rng = random.Random(7)
    seen_ops, seen_dirs, depths = set(), set(), set()
    for p in val_pairs[:40]:
        sc = R.load_scene(p["scene"], categories)
        for _ in range(25):
            t = R.random_program(sc, rng)
            R.check_program(t, sc)
            text = R.print_program(t)
            assert " " not in text
            assert R.parse_program(text) == t
            spaced = text.replace(",", " , ").replace("(", " ( ").replace(")", " ) ")
            assert R.parse_program(" \n" + spaced + "\t") == t
            depths.add(R.program_depth(t))
            for leaf in R.iter_leaves(t):
                seen_ops.add(leaf[0])
                if len(leaf) == 3:
                    seen_dirs.add(leaf[2])
                if leaf[0] == "reachable_by_arm":
                    assert R.resolve_ref(sc, leaf[1]).holds_humans
    assert seen_ops == set(R.LEAVES)
    assert seen_dirs == set(R.DIRS)
    assert depths == {1, 2, 3, 4}
    assert R.print_program(R.parse_program("and(attach(wall0, up), face(obj2, null))")) == \
        "and(attach(wall0,up),face(obj2))"


def test_reference_clockwise_floor_is_reversed():
    ccw = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
    cw = [ccw[0]] + ccw[:0:-1]
    a = R.load_scene({"floor": ccw, "objects": []})
    b = R.load_scene({"floor": cw, "objects": []})
    assert a.floor == b.floor
    assert [w.k for w in a.walls] == [0, 3, 2, 1]  # south wall faces north, east wall faces west, ...


# --------------------------------------------------------------------------
# bulk: exec-batch on val partial scenes and fixture scenes


def test_exec_batch_val_pairs(placer, tmp_path, val_pairs, categories):
    jobs, expected, cache = [], {}, {}
    # At least 1,000 programs whichever val set is found (the 100 shared
    # pairs, or the 40 embedded ones on a clone without shared/).
    per_pair = max(PROGRAMS_PER_VAL_PAIR, -(-1000 // len(val_pairs)))
    for p in val_pairs:
        sc = R.load_scene(p["scene"], categories)
        rng = random.Random(f"val:{p['id']}")
        for n in range(per_pair):
            text = R.print_program(R.random_program(sc, rng))
            jid = f"{p['id']}-{n:03d}"
            size = p["query"]["size"]
            jobs.append({"id": jid, "scene": p["scene"], "object": p["query"]["category"], "size": size,
                         "program": text, "_where": f"{p['id']} ({p['scene'].get('id')})"})
            expected[jid] = reference_mask(p["scene"], size, text, categories, p["query"]["category"], cache=cache,
                                           key=p["id"])
    assert len(jobs) >= 1000
    masks = run_batch(placer, tmp_path, [{k: v for k, v in j.items() if k != "_where"} for j in jobs])
    compare_all(jobs, masks, expected)


def test_exec_batch_fixture_scenes(placer, tmp_path, fixture_scenes, categories):
    jobs, expected, cache = [], {}, {}
    for path, scene in fixture_scenes:
        sc = R.load_scene(scene, categories)
        for cat, size in FIXTURE_QUERIES:
            rng = random.Random(f"fixture:{path.name}:{cat}")
            for n in range(PROGRAMS_PER_FIXTURE_QUERY):
                text = R.print_program(R.random_program(sc, rng))
                jid = f"{path.stem}-{cat}-{n:03d}"
                # the scene as a path string here (the val test passes scene objects)
                jobs.append({"id": jid, "scene": str(path), "object": cat, "size": list(size),
                             "program": text, "_where": f"{path.name} (query {cat} {list(size)})"})
                expected[jid] = reference_mask(scene, size, text, categories, cat, cache=cache, key=(path.name, cat))
    masks = run_batch(placer, tmp_path, [{k: v for k, v in j.items() if k != "_where"} for j in jobs])
    compare_all(jobs, masks, expected)


# Edge cases the world-v1 data lacks: oblique walls, clockwise floors, rooms
# without objects, headings at exact 45-degree ties, negative / > 360 headings,
# holds_humans overrides (a door's override is ignored), unknown categories.
SYNTHETIC_SCENES = {
    "oblique_pentagon": {
        "format": "placer-scene/1", "id": "oblique_pentagon", "room_type": "bedroom",
        "floor": [[0.0, 0.0], [4.0, 0.0], [5.0, 1.5], [3.0, 3.2], [0.0, 3.0]],
        "objects": [
            {"category": "door", "size": [0.9, 0.9], "position": [1.0, 0.45], "heading": 0.0, "holds_humans": True},
            {"category": "double_bed", "size": [1.8, 2.1], "position": [1.5, 1.9], "heading": 180.0,
             "holds_humans": False},
            {"category": "chair", "size": [0.5, 0.52], "position": [3.6, 1.2], "heading": 45.0},
            {"category": "nightstand", "size": [0.5, 0.42], "position": [0.3, 2.5], "heading": 134.999,
             "holds_humans": True},
            {"category": "stool", "size": [0.42, 0.36], "position": [3.0, 0.4], "heading": -90.0},
            {"category": "mystery_box", "size": [0.7, 0.3], "position": [4.2, 1.4], "heading": 405.0},
        ],
    },
    "clockwise_l": {
        "format": "placer-scene/1", "id": "clockwise_l", "room_type": "livingroom",
        "floor": [[-2.0, -1.5], [-2.0, 2.5], [0.5, 2.5], [0.5, 0.5], [3.0, 0.5], [3.0, -1.5]],
        "objects": [
            {"category": "door", "size": [0.85, 0.85], "position": [2.4, -1.075], "heading": 0.0},
            {"category": "multi_seat_sofa", "size": [2.2, 0.9], "position": [-1.55, 0.6], "heading": 90.0},
            {"category": "coffee_table", "size": [1.1, 0.6], "position": [-0.3, 0.6], "heading": 272.0},
            {"category": "armchair", "size": [0.8, 0.8], "position": [1.2, -0.4], "heading": 225.0},
        ],
    },
    "empty_room": {
        "format": "placer-scene/1", "id": "empty_room", "room_type": "library",
        "floor": [[0.15, -0.35], [3.05, -0.35], [3.05, 2.55], [0.15, 2.55]],
        "objects": [],
    },
    "triangle": {
        "format": "placer-scene/1", "id": "triangle", "room_type": "bedroom",
        "floor": [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]],
        "objects": [
            {"category": "single_bed", "size": [1.0, 2.0], "position": [0.6, 1.0], "heading": -0.0},
            {"category": "wardrobe", "size": [1.4, 0.6], "position": [2.2, 0.3], "heading": 359.0},
        ],
    },
    # Tucking both ways: chairs tucked under a straight table and a turned
    # desk, one of them turned as ProcTHOR jitters them.
    "tucked_dining": {
        "format": "placer-scene/1", "id": "tucked_dining", "room_type": "diningroom",
        "floor": [[0.0, 0.0], [7.0, 0.0], [7.0, 3.6], [0.0, 3.6]],
        "objects": [
            {"category": "door", "size": [0.9, 0.9], "position": [4.5, 0.45], "heading": 0.0},
            {"category": "dining_table", "size": [1.6, 0.9], "position": [2.0, 1.8], "heading": 0.0},
            {"category": "dining_chair", "size": [0.45, 0.5], "position": [2.0, 1.2], "heading": 0.0},
            {"category": "dining_chair", "size": [0.45, 0.5], "position": [2.35, 2.43], "heading": 187.9},
            {"category": "desk", "size": [1.2, 0.6], "position": [4.4, 3.1], "heading": 172.5},
            {"category": "chair", "size": [0.5, 0.52], "position": [1.0, 1.7], "heading": 90.0},
            {"category": "dining_chair", "size": [0.45, 0.5], "position": [6.0, 0.6], "heading": 0.0},
            {"category": "dining_chair", "size": [0.45, 0.5], "position": [6.0, 2.0], "heading": 180.0},
        ],
    },
}
SYNTHETIC_QUERIES = (("chair", (0.5, 0.52)), ("wardrobe", (1.4, 0.6)), ("dining_chair", (0.45, 0.5)),
                     ("dining_table", (1.6, 0.9)))


def test_exec_batch_synthetic_scenes(placer, tmp_path, categories):
    jobs, expected, cache = [], {}, {}
    for name, scene in SYNTHETIC_SCENES.items():
        sc = R.load_scene(scene, categories)
        for cat, size in SYNTHETIC_QUERIES:
            rng = random.Random(f"synthetic:{name}:{cat}")
            for n in range(PROGRAMS_PER_FIXTURE_QUERY):
                text = R.print_program(R.random_program(sc, rng))
                jid = f"{name}-{cat}-{n:03d}"
                jobs.append({"id": jid, "scene": scene, "object": cat, "size": list(size),
                             "program": text, "_where": f"synthetic {name} (query {cat} {list(size)})"})
                expected[jid] = reference_mask(scene, size, text, categories, cat, cache=cache, key=(name, cat))
    masks = run_batch(placer, tmp_path, [{k: v for k, v in j.items() if k != "_where"} for j in jobs])
    compare_all(jobs, masks, expected)


def test_reference_synthetic_scene_details(categories):
    sc = R.load_scene(SYNTHETIC_SCENES["oblique_pentagon"], categories)
    assert [o.k for o in sc.objects] == [0, 2, 1, 1, 3, 1]
    assert [o.holds_humans for o in sc.objects] == [False, False, True, True, True, False]
    cw = R.load_scene(SYNTHETIC_SCENES["clockwise_l"], categories)
    assert cw.floor[0] == (-2.0, -1.5) and cw.floor[1] == (3.0, -1.5)


# --------------------------------------------------------------------------
# a handful through plain `placer exec`


def _single_cases(val_pairs, fixture_scenes):
    cases = []
    for p in val_pairs[::20]:
        cases.append((p["id"], p["scene"], p["query"]["category"], p["query"]["size"], 0.05))
    for path, scene in fixture_scenes:
        cases.append((path.name, scene, "nightstand", [0.5, 0.42], 0.05))
    p = val_pairs[1]
    cases.append((p["id"] + "@r0.1", p["scene"], p["query"]["category"], p["query"]["size"], 0.1))
    cases.append((p["id"] + "@r0.04", p["scene"], p["query"]["category"], p["query"]["size"], 0.04))
    return cases


def test_exec_single(placer, tmp_path, val_pairs, fixture_scenes, categories):
    bad = []
    for n, (where, scene, cat, size, res) in enumerate(_single_cases(val_pairs, fixture_scenes)):
        sc = R.load_scene(scene, categories)
        rng = random.Random(f"single:{where}")
        progs = [R.print_program(R.random_program(sc, rng)) for _ in range(2)]
        # the same tree in free whitespace with explicit nulls, passed inline
        progs.append(progs[0].replace(",", " , ").replace("(", "( ").replace(")", " )"))
        progs.append(f"and(face(wall0, null), align(wall{len(sc.walls) - 1} ,null))")
        scene_file = tmp_path / f"scene{n}.json"
        scene_file.write_text(json.dumps(scene))
        for m, text in enumerate(progs):
            out = tmp_path / f"m{n}_{m}.npy"
            if m % 2 == 0:
                prog_file = tmp_path / f"p{n}_{m}.txt"
                prog_file.write_text(text)
                prog_arg = f"@{prog_file}"
            else:
                prog_arg = text
            args = ["exec", scene_file, "--object", cat, "--size", repr(float(size[0])), repr(float(size[1])),
                    "--program", prog_arg, "--out", out]
            if res != 0.05:
                args += ["--resolution", repr(res)]
            r = run_placer(placer, *args)
            if r.returncode != 0:
                bad.append(f"scene {where}: program {text}: exit {r.returncode}: {r.stderr.strip()}")
                continue
            want, grid = reference_mask(scene, size, text, categories, cat, resolution=res)
            got = load_mask(out)
            d = mask_diff(got, want)
            if d:
                bad.append(describe(where, text, d, grid, first_cell(got, want)))
    assert not bad, "\n".join(bad[:MAX_REPORTED])


# --------------------------------------------------------------------------
# errors


BASE_SCENE = {
    "format": "placer-scene/1",
    "id": "error-base",
    "room_type": "bedroom",
    "floor": [[0.0, 0.0], [4.2, 0.0], [4.2, 3.6], [0.0, 3.6]],
    "objects": [
        {"category": "door", "size": [0.9, 0.9], "position": [0.6, 0.45], "heading": 0.0},
        {"category": "double_bed", "size": [1.8, 2.1], "position": [2.1, 2.55], "heading": 180.0},
        {"category": "nightstand", "size": [0.5, 0.42], "position": [0.85, 3.39], "heading": 180.0},
    ],
}
BASE_TEXT = json.dumps(BASE_SCENE)
GOOD_PROGRAM = "and(attach(obj1,left),face(wall2))"


def _scene_with(**kw):
    return json.dumps(BASE_SCENE | kw)


ERROR_CASES = {
    "malformed_json": dict(scene=BASE_TEXT[:-7]),
    "trailing_garbage_json": dict(scene=BASE_TEXT + " }"),
    "nan_floor": dict(scene=BASE_TEXT.replace("[4.2, 3.6]", "[NaN, 3.6]", 1)),
    "nan_position": dict(scene=BASE_TEXT.replace("[2.1, 2.55]", "[NaN, 2.55]", 1)),
    "bow_tie_floor": dict(scene=_scene_with(floor=[[0.0, 0.0], [4.2, 0.0], [0.0, 3.6], [4.2, 3.6]], objects=[])),
    "two_vertex_floor": dict(scene=_scene_with(floor=[[0.0, 0.0], [4.2, 0.0]], objects=[])),
    "zero_size": dict(size=("0", "0.42")),
    "negative_size": dict(size=("-0.5", "0.42")),
    "nan_size": dict(size=("NaN", "0.42")),
    "unknown_object_category": dict(object="flying_carpet"),
    "unparsable_program": dict(program="and(attach(wall0,up)"),
    "unknown_direction": dict(program="attach(wall0,north)"),
    "obj99": dict(program="and(face(obj99),align(wall0))"),
    "wall99": dict(program="attach(wall99,up)"),
    "reachable_by_arm_nightstand": dict(program="reachable_by_arm(obj2,up)"),
    "reachable_by_arm_door": dict(program="reachable_by_arm(obj0,up)"),
    "reachable_by_arm_wall": dict(program="or(align(obj1),reachable_by_arm(wall0,up))"),
    "missing_program_file": dict(program="@/nonexistent/dir/program.txt"),
    "missing_scene_file": dict(scene_path="/nonexistent/dir/scene.json"),
    "unwritable_out": dict(out="/nonexistent/dir/m.npy"),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_exec_errors(placer, tmp_path, case):
    c = ERROR_CASES[case]
    scene_file = Path(c["scene_path"]) if "scene_path" in c else tmp_path / "scene.json"
    if "scene_path" not in c:
        scene_file.write_text(c.get("scene", BASE_TEXT))
    prog_file = tmp_path / "program.txt"
    prog = c.get("program", GOOD_PROGRAM)
    if prog.startswith("@"):
        prog_arg = prog
    else:
        prog_file.write_text(prog)
        prog_arg = f"@{prog_file}"
    if "out" in c:
        out = Path(c["out"])
    else:
        out = tmp_path / "out" / "m.npy"
        out.parent.mkdir()
    before = set(tmp_path.rglob("*"))
    w, d = c.get("size", ("0.5", "0.42"))
    r = run_placer(placer, "exec", scene_file, "--object", c.get("object", "nightstand"), "--size", w, d,
                   "--program", prog_arg, "--out", out)
    lines = r.stderr.splitlines()
    assert r.returncode == 2, f"{case}: exit {r.returncode}, stderr {r.stderr!r}"
    assert len(lines) == 1 and lines[0].strip(), f"{case}: expected exactly one stderr line, got {r.stderr!r}"
    assert "panicked" not in r.stderr and "RUST_BACKTRACE" not in r.stderr, f"{case}: panic: {r.stderr!r}"
    assert not out.exists(), f"{case}: output file {out} left behind"
    assert set(tmp_path.rglob("*")) == before, f"{case}: stray files {set(tmp_path.rglob('*')) - before}"


def test_exec_good_base_case_succeeds(placer, tmp_path, categories):
    """The error cases above differ from this one by one thing each."""
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(BASE_TEXT)
    out = tmp_path / "m.npy"
    r = run_placer(placer, "exec", scene_file, "--object", "nightstand", "--size", "0.5", "0.42",
                   "--program", GOOD_PROGRAM, "--out", out)
    assert r.returncode == 0, r.stderr
    want, grid = reference_mask(BASE_SCENE, (0.5, 0.42), GOOD_PROGRAM, categories, "nightstand")
    d = mask_diff(load_mask(out), want)
    assert d is None, describe("error-base", GOOD_PROGRAM, d)
    assert want.any()
    # reachable_by_arm on the bed is fine
    r = run_placer(placer, "exec", scene_file, "--object", "nightstand", "--size", "0.5", "0.42",
                   "--program", "reachable_by_arm(obj1,down)", "--out", out)
    assert r.returncode == 0, r.stderr


def test_exec_batch_bad_job_exits_2(placer, tmp_path):
    jobs = tmp_path / "jobs.jsonl"
    good = {"id": "a", "scene": BASE_SCENE, "object": "nightstand", "size": [0.5, 0.42], "program": GOOD_PROGRAM}
    bad = good | {"id": "b", "program": "face(obj99)"}
    jobs.write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    r = run_placer(placer, "exec-batch", "--jobs", jobs, "--out-dir", out_dir)
    assert r.returncode == 2, f"exit {r.returncode}, stderr {r.stderr!r}"
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].strip(), r.stderr
    assert "panicked" not in r.stderr
    assert not (out_dir / "b.npy").exists()


def test_exec_batch_writes_more_masks_than_it_may_open_files(placer, tmp_path):
    """Masks are staged to be put in place together, but each is closed once
    written: a batch of more jobs than the process may hold files open
    (here 64) still writes every one."""
    import resource

    good = {"scene": BASE_SCENE, "object": "nightstand", "size": [0.5, 0.42], "program": GOOD_PROGRAM}
    jobs = tmp_path / "jobs.jsonl"
    jobs.write_text("".join(json.dumps(good | {"id": f"m{n:03d}"}) + "\n" for n in range(150)))
    out_dir = tmp_path / "out"
    low = lambda: resource.setrlimit(resource.RLIMIT_NOFILE, (64, 64))  # noqa: E731
    r = subprocess.run([str(placer), "exec-batch", "--jobs", str(jobs), "--out-dir", str(out_dir)],
                       capture_output=True, text=True, timeout=120, preexec_fn=low)
    assert r.returncode == 0, r.stderr
    assert len(list(out_dir.glob("*.npy"))) == 150


def test_reference_and_docs_speak_the_binary_grammar(placer, repo):
    """The leaf vocabulary lives once, in placer-dsl; the NumPy reference and
    docs/dsl.md are checked against what the binary says it is."""
    g = json.loads(subprocess.run([str(placer), "grammar", "--grammar", "v2"], capture_output=True, text=True,
                                  check=True).stdout)
    kinds = [k["name"] for k in g["kinds"]]
    # `gap` names its band in numbers, which no model decodes: executed, not in a grammar.
    assert tuple(kinds) + ("gap",) == R.LEAVES
    sides = {d for d in g["directions"] if d != "null"}
    assert sides == set(R.DIRS)
    for k in g["kinds"]:
        takes = {g["directions"][d] for d in k["directions"]}
        assert takes in (sides, {"null"}), k
        assert k["needs_human_reference"] == (k["name"] == "reachable_by_arm"), k
    docs = (repo / "docs/dsl.md").read_text()
    grammar_block = docs[docs.index("leaf    :="):docs.index("ref     :=")]
    assert [w for w in R.LEAVES if f'"{w}"' in grammar_block] == list(R.LEAVES)
    assert all(f'"{d}"' in docs[docs.index("dir     :="):] for d in sides)
