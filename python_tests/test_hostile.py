"""Hostile input: sizes and scales a real user never meets are refused fast,
with one line naming the field and the limit; outputs never destroy a file
(an input, a device, a folder) and are all written or none."""

from __future__ import annotations

import json
import math
import os
import re
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from _paths import REPO

BEDROOM = json.loads((REPO / "fixtures/scenes/rect-bedroom.json").read_text())
PROGRAM = "attach(wall0,up)"
# Every command here must answer well within this on a 2-core machine.
SECONDS = 20.0


def run(placer: Path, *args, stdin=None) -> subprocess.CompletedProcess:
    start = time.monotonic()
    p = subprocess.run([str(placer), *map(str, args)], capture_output=True, timeout=120, input=stdin)
    p.seconds = time.monotonic() - start
    return p


def assert_refused(p: subprocess.CompletedProcess, *needles: str) -> str:
    err = p.stderr.decode("utf-8", "replace")
    assert p.returncode == 2, (p.returncode, err)
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1, err
    assert "panicked" not in err and "RUST_BACKTRACE" not in err and "\0" not in err, err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert p.seconds < SECONDS, p.seconds
    return lines[0]


def write_scene(path: Path, scene: dict) -> Path:
    path.write_text(json.dumps(scene))
    return path


def with_objects(n: int) -> dict:
    chairs = [{"category": "chair", "size": [0.1, 0.1], "position": [0.3 + (k % 30) * 0.12, 0.3 + (k // 30 % 25) * 0.12],
               "heading": 0.0} for k in range(n)]
    return {**BEDROOM, "objects": BEDROOM["objects"] + chairs}


def circle_floor(n: int) -> dict:
    floor = [[5 + 4 * math.cos(2 * math.pi * k / n), 5 + 4 * math.sin(2 * math.pi * k / n)] for k in range(n)]
    return {"format": "placer-scene/1", "floor": floor, "objects": []}


@pytest.mark.parametrize("command", ["exec", "suggest"])
@pytest.mark.parametrize("scene,field", [
    (lambda: with_objects(300), "objects"),
    (lambda: with_objects(20_000), "objects"),
    (lambda: circle_floor(3_000), "floor"),
    (lambda: circle_floor(100_000), "floor"),
])
def test_too_many_objects_or_vertices_are_refused_fast(placer, tmp_path, command, scene, field):
    s = write_scene(tmp_path / "s.json", scene())
    out = tmp_path / "m.npy"
    extra = ["--program", PROGRAM] if command == "exec" else []
    p = run(placer, command, s, "--object", "nightstand", *extra, "--out", out)
    assert_refused(p, field, "limit")
    assert not out.exists()


def test_many_objects_within_the_limit_are_fine(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", with_objects(250))
    p = run(placer, "suggest", s, "--object", "nightstand", "--json")
    assert p.returncode in (0, 2), p.stderr
    assert p.seconds < SECONDS


@pytest.mark.parametrize("edit,field", [
    (lambda s: s["objects"][1].update(heading=2e40), "objects[1].heading"),
    (lambda s: s["objects"][1].update(size=[1e39, 1.0]), "objects[1].size"),
    (lambda s: s["objects"][1].update(size=[0.5, 1e6]), "objects[1].size"),
    (lambda s: s["objects"][1].update(position=[1e30, 1.0]), "objects[1].position"),
    (lambda s: s["floor"].__setitem__(1, [1e155, 0.0]), "floor[1]"),
])
@pytest.mark.parametrize("command", ["exec", "suggest"])
def test_huge_numbers_are_refused_by_field(placer, tmp_path, edit, field, command):
    scene = json.loads(json.dumps(BEDROOM))
    edit(scene)
    s = write_scene(tmp_path / "s.json", scene)
    extra = ["--program", PROGRAM] if command == "exec" else []
    p = run(placer, command, s, "--object", "nightstand", *extra, "--png", tmp_path / "p.png")
    assert_refused(p, field, "limit")
    assert not (tmp_path / "p.png").exists()


def test_huge_query_size_is_refused(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    p = run(placer, "suggest", s, "--object", "nightstand", "--size", "1e308", "1e308")
    assert_refused(p, "size", "1000")


@pytest.mark.parametrize("args", [
    ["--resolution", "0.00103"],
    ["--resolution", "0.001"],
])
def test_fine_grids_with_pictures_finish_or_are_refused_fast(placer, tmp_path, args):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    png = tmp_path / "p.png"
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--png", png, *args)
    assert p.returncode in (0, 2), p.stderr
    assert p.seconds < SECONDS
    if p.returncode == 0:
        header = png.read_bytes()[16:24]
        w, h = int.from_bytes(header[:4], "big"), int.from_bytes(header[4:], "big")
        assert max(w, h) <= 4096 + 2 * 16


def test_a_200_m_room_suggests_and_draws_fast(placer, tmp_path):
    scene = {"format": "placer-scene/1", "floor": [[0, 0], [200, 0], [200, 150], [0, 150]],
             "objects": [{"category": "double_bed", "size": [1.8, 2.1], "position": [100, 148.9], "heading": 180}]}
    s = write_scene(tmp_path / "s.json", scene)
    p = run(placer, "suggest", s, "--object", "nightstand", "--png", tmp_path / "p.png", "--out", tmp_path / "m.npy")
    assert p.returncode == 0, p.stderr
    assert p.seconds < SECONDS


def test_a_large_object_within_the_limits_draws_fast(placer, tmp_path):
    scene = json.loads(json.dumps(BEDROOM))
    scene["objects"].append({"category": "chair", "size": [0.5, 999.0], "position": [2.0, 1.0], "heading": 37.0})
    s = write_scene(tmp_path / "s.json", scene)
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--png", tmp_path / "p.png")
    assert p.returncode == 0, p.stderr
    assert p.seconds < SECONDS


def snapshot(folder: Path) -> dict:
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("target", ["--out", "--png"])
@pytest.mark.parametrize("command", ["exec", "suggest"])
def test_an_input_is_never_overwritten(placer, tmp_path, target, command):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    before = snapshot(tmp_path)
    extra = ["--program", PROGRAM] if command == "exec" else []
    p = run(placer, command, s, "--object", "nightstand", *extra, target, tmp_path / "." / "s.json")
    assert_refused(p, "input")
    assert snapshot(tmp_path) == before


def test_a_program_file_is_never_overwritten(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    prog = tmp_path / "p.txt"
    prog.write_text(PROGRAM)
    before = snapshot(tmp_path)
    p = run(placer, "exec", s, "--object", "nightstand", "--program", f"@{prog}", "--out", prog)
    assert_refused(p, "input")
    assert snapshot(tmp_path) == before


def test_extract_never_overwrites_its_dataset(placer, tmp_path):
    d = tmp_path / "ds"
    (d / "scenes").mkdir(parents=True)
    (d / "categories.json").write_text((REPO / "data/default/categories.json").read_text())
    lines = (REPO / "data/default/scenes/train.jsonl").read_text().splitlines()[:3]
    (d / "scenes/train.jsonl").write_text("\n".join(lines) + "\n")
    (d / "scenes/val.jsonl").write_text(lines[0] + "\n")
    before = snapshot(tmp_path)
    p = run(placer, "extract", "--data", d, "--out", d / "scenes/train.jsonl")
    assert_refused(p, "input")
    assert snapshot(tmp_path) == before


def test_outputs_are_all_written_or_none(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    same = tmp_path / "x"
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--out", same, "--png", same)
    assert_refused(p, "two outputs")
    assert not same.exists()
    old = tmp_path / "o.npy"
    old.write_bytes(b"keep me")
    folder = tmp_path / "existing"
    folder.mkdir()
    before = snapshot(tmp_path)
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--out", old, "--png", folder)
    assert_refused(p, "folder")
    assert snapshot(tmp_path) == before


@pytest.mark.skipif(os.geteuid() != 0, reason="mknod needs root")
def test_a_device_is_written_as_it_is(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    dev = tmp_path / "null"
    os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--out", dev)
    assert p.returncode == 0, p.stderr
    assert stat.S_ISCHR(os.stat(dev).st_mode)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--out", fifo)
    assert_refused(p, "not a regular file")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_an_output_name_at_the_length_limit_works(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    out = tmp_path / ("m" * 251 + ".npy")
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--out", out)
    assert p.returncode == 0, p.stderr
    assert out.exists()
    assert [f.name for f in tmp_path.iterdir() if f.name.startswith(".")] == []


def jobs_file(path: Path, jobs: list) -> Path:
    path.write_text("".join((j if isinstance(j, str) else json.dumps(j)) + "\n" for j in jobs))
    return path


GOOD_JOB = {"id": "a", "scene": BEDROOM, "object": "nightstand", "program": PROGRAM}


@pytest.mark.parametrize("bad,needle", [
    (GOOD_JOB | {"id": "b", "program": "face(obj99)"}, ":3"),
    (GOOD_JOB | {"id": "b", "scene": "no-such-scene.json"}, ":3"),
    (GOOD_JOB | {"id": "b" * 300}, ":3"),
    (GOOD_JOB | {"id": "b\u0000c"}, ":3"),
    (GOOD_JOB | {"id": "../escape"}, ":3"),
    (GOOD_JOB, "line 1"),
    ("{not json", ":3"),
])
def test_exec_batch_checks_every_job_before_writing_any(placer, tmp_path, bad, needle):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.npy").write_bytes(b"old mask")
    jobs = jobs_file(tmp_path / "jobs.jsonl", [GOOD_JOB, GOOD_JOB | {"id": "c"}, bad])
    before = snapshot(tmp_path)
    p = run(placer, "exec-batch", "--jobs", jobs, "--out-dir", out)
    assert_refused(p, needle)
    assert snapshot(tmp_path) == before


def test_exec_batch_creates_nothing_when_the_jobs_cannot_be_read(placer, tmp_path):
    out = tmp_path / "out"
    p = run(placer, "exec-batch", "--jobs", tmp_path / "missing.jsonl", "--out-dir", out)
    assert_refused(p, "missing.jsonl")
    assert not out.exists()


def test_exec_batch_writes_every_mask(placer, tmp_path):
    jobs = jobs_file(tmp_path / "jobs.jsonl", [GOOD_JOB, GOOD_JOB | {"id": "c"}])
    p = run(placer, "exec-batch", "--jobs", jobs, "--out-dir", tmp_path / "out")
    assert p.returncode == 0, p.stderr
    assert sorted(f.name for f in (tmp_path / "out").iterdir()) == ["a.npy", "c.npy"]


def test_eval_refuses_a_door_query_and_a_resolution_with_pairs(placer, tmp_path):
    pairs = tmp_path / "pairs"
    pairs.mkdir()
    src = sorted((REPO / "data/default/pairs/val").glob("*.json"))[0]
    pair = json.loads(src.read_text())
    pair["query"]["category"] = "door"
    (pairs / src.name).write_text(json.dumps(pair))
    (pairs / pair["mask"]).write_bytes((src.parent / pair["mask"]).read_bytes())
    assert_refused(run(placer, "eval", "--pairs", pairs, "--predictor", "free"), "query.category", "door")
    assert_refused(run(placer, "eval", "--predictor", "free", "--resolution", "0"), "--resolution")


def test_negative_numbers_name_their_flag(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--overlap-tolerance", "-0.5")
    assert_refused(p, "--overlap-tolerance")
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--resolution", "-1")
    assert_refused(p, "--resolution")


def test_a_byte_order_mark_is_accepted(placer, tmp_path):
    s = tmp_path / "s.json"
    s.write_bytes("\ufeff".encode() + json.dumps(BEDROOM).encode())
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM)
    assert p.returncode == 0, p.stderr


def test_extract_names_or_skips_a_line_that_is_not_utf8(placer, tmp_path):
    d = tmp_path / "ds"
    (d / "scenes").mkdir(parents=True)
    (d / "categories.json").write_text((REPO / "data/default/categories.json").read_text())
    lines = (REPO / "data/default/scenes/train.jsonl").read_text().splitlines()[:3]
    (d / "scenes/train.jsonl").write_bytes(b"\n".join([lines[0].encode(), b"\xff\xfe{bad", lines[1].encode()]) + b"\n")
    (d / "scenes/val.jsonl").write_text(lines[0] + "\n")
    out = tmp_path / "programs.jsonl"
    line = assert_refused(run(placer, "extract", "--data", d, "--out", out), "train.jsonl:2", "UTF-8")
    assert line.count("train.jsonl:2") == 1, line
    p = run(placer, "extract", "--data", d, "--out", out, "--bad-lines", "skip", "--json")
    assert p.returncode == 0, p.stderr
    assert "skipped 1" in p.stderr.decode()


@pytest.mark.parametrize("command", ["exec", "suggest"])
def test_endless_or_oversized_scene_files_are_refused(placer, tmp_path, command):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (17 << 20) + json.dumps(BEDROOM).encode())
    extra = ["--program", PROGRAM] if command == "exec" else []
    for scene in [big, Path("/dev/zero")]:
        p = run(placer, command, scene, "--object", "nightstand", *extra)
        assert_refused(p, str(scene), "limit of 16 MiB")


def test_a_bad_dataset_line_is_named_once(placer, tmp_path):
    d = tmp_path / "ds"
    (d / "scenes").mkdir(parents=True)
    (d / "categories.json").write_text((REPO / "data/default/categories.json").read_text())
    lines = (REPO / "data/default/scenes/train.jsonl").read_text().splitlines()[:3]
    lines.insert(1, lines[0].replace('"floor"', '"flor"'))
    (d / "scenes/train.jsonl").write_text("\n".join(lines) + "\n")
    (d / "scenes/val.jsonl").write_text(lines[0] + "\n")
    line = assert_refused(run(placer, "extract", "--data", d, "--out", tmp_path / "o.jsonl"), "train.jsonl:2", "floor")
    assert line.count("train.jsonl:2") == 1, line


# Round two (issue 27): model folders and user folders are inputs too,
# outputs are all or nothing, crafted files and flags are refused.


def model_copy(tmp_path: Path) -> Path:
    import shutil

    m = tmp_path / "model"
    shutil.copytree(REPO / "models/default", m)
    return m


@pytest.mark.parametrize("command,target,name", [
    ("suggest", "--out", "categories.json"),
    ("suggest", "--png", "generator/model.bpk"),
    ("synthesize", "--out", "sizes.json"),
])
def test_a_model_folders_files_are_never_outputs(placer, tmp_path, command, target, name):
    model = model_copy(tmp_path)
    s = write_scene(tmp_path / "s.json", BEDROOM)
    linked = tmp_path / "linked.json"
    os.link(model / name, linked)
    before = snapshot(tmp_path)
    extra = ["--object", "nightstand"] if command == "suggest" else []
    for out in [model / name, linked]:
        p = run(placer, command, s, *extra, "--model", model, target, out)
        assert_refused(p, "input")
    assert snapshot(tmp_path) == before


def test_exec_batch_never_writes_over_a_jobs_scene_or_table(placer, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    write_scene(out / "a.npy", BEDROOM)
    (out / "c.npy").write_text((REPO / "data/default/categories.json").read_text())
    jobs = jobs_file(tmp_path / "jobs.jsonl", [GOOD_JOB | {"scene": "out/a.npy"}])
    before = snapshot(tmp_path)
    assert_refused(run(placer, "exec-batch", "--jobs", jobs, "--out-dir", out), "a.npy", "input")
    jobs = jobs_file(tmp_path / "jobs.jsonl", [GOOD_JOB | {"id": "c"}])
    before = snapshot(tmp_path)
    p = run(placer, "exec-batch", "--jobs", jobs, "--out-dir", out, "--categories", out / "c.npy")
    assert_refused(p, "c.npy", "input")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("png", ["/dev/full", "p" * 300 + ".png"])
def test_exec_replaces_nothing_when_a_second_output_fails(placer, tmp_path, png):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    old = tmp_path / "m.npy"
    old.write_bytes(b"keep me")
    before = snapshot(tmp_path)
    target = png if png.startswith("/") else tmp_path / png
    p = run(placer, "exec", s, "--object", "nightstand", "--program", PROGRAM, "--out", old, "--png", target)
    assert_refused(p)
    assert snapshot(tmp_path) == before
    assert [f.name for f in tmp_path.iterdir() if f.name.startswith(".")] == []


@pytest.mark.parametrize("floor_id", ["f" * 300, "a\u0000b"])
def test_synthesize_replaces_nothing_for_a_bad_floor_id(placer, tmp_path, floor_id):
    s = write_scene(tmp_path / "s.json", {**BEDROOM, "id": floor_id})
    old = tmp_path / "r.jsonl"
    old.write_text("keep me\n")
    before = snapshot(tmp_path)
    p = run(placer, "synthesize", s, "--out", old, "--png-dir", tmp_path / "png")
    assert_refused(p)
    assert snapshot(tmp_path) == before
    assert not (tmp_path / "png").exists()


def test_exec_batch_replaces_nothing_when_a_target_is_a_full_device(placer, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.npy").write_bytes(b"old mask")
    (out / "c.npy").symlink_to("/dev/full")
    jobs = jobs_file(tmp_path / "jobs.jsonl", [GOOD_JOB, GOOD_JOB | {"id": "c"}])
    before = snapshot(out)
    assert_refused(run(placer, "exec-batch", "--jobs", jobs, "--out-dir", out), "c.npy")
    assert (out / "a.npy").read_bytes() == b"old mask"
    assert sorted(f.name for f in out.iterdir()) == ["a.npy", "c.npy"]


@pytest.mark.parametrize("flag,value", [("--d-model", "6"), ("--d-model", "1099511627776"), ("--layers", "0"),
                                        ("--epochs", "0")])
def test_train_synth_checks_its_flags_before_writing(placer, tmp_path, flag, value):
    new = tmp_path / "new"
    p = run(placer, "train-synth", "--out", new, flag, value)
    assert_refused(p, flag)
    assert not new.exists()


def test_train_synth_never_writes_into_a_users_folder(placer, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "sizes.json").write_text("mine")
    before = snapshot(tmp_path)
    for extra in [[], ["--resume"]]:
        p = run(placer, "train-synth", "--out", mine, "--epochs", "1", "--d-model", "16", *extra)
        assert_refused(p, str(mine), ".placer-run")
    assert snapshot(tmp_path) == before


def test_bootstrap_never_writes_into_a_users_folder(placer, tmp_path):
    proj = tmp_path / "proj"
    (proj / "generator").mkdir(parents=True)
    (proj / "generator/notes.txt").write_text("mine")
    (proj / "config.json").write_text("{\"mine\": true}")
    before = snapshot(tmp_path)
    for extra in [[], ["--resume"]]:
        p = run(placer, "bootstrap", "--iters", "0", "--epochs", "1", "--out", proj, *extra)
        assert_refused(p, str(proj), ".placer-run")
    assert snapshot(tmp_path) == before
    fresh = tmp_path / "fresh"
    assert_refused(run(placer, "bootstrap", "--resume", "--out", fresh), "--resume", ".placer-run")
    assert not fresh.exists()


def test_bootstrap_never_writes_into_its_dataset(placer, tmp_path):
    d = tmp_path / "ds"
    (d / "scenes").mkdir(parents=True)
    (d / "categories.json").write_text((REPO / "data/default/categories.json").read_text())
    lines = (REPO / "data/default/scenes/train.jsonl").read_text().splitlines()[:3]
    (d / "scenes/train.jsonl").write_text("\n".join(lines) + "\n")
    (d / "scenes/val.jsonl").write_text(lines[0] + "\n")
    before = snapshot(tmp_path)
    p = run(placer, "bootstrap", "--data", d, "--out", d, "--iters", "0", "--epochs", "1")
    assert_refused(p, str(d))
    assert snapshot(tmp_path) == before


def crafted_pairs(tmp_path: Path, shape: str) -> Path:
    pairs = tmp_path / "pairs"
    pairs.mkdir()
    src = sorted((REPO / "data/default/pairs/val").glob("*.json"))[0]
    pair = json.loads(src.read_text())
    (pairs / src.name).write_text(json.dumps(pair))
    header = ("{'descr': '|u1', 'fortran_order': False, 'shape': %s, }" % shape).encode()
    header += b" " * ((-(10 + len(header) + 1)) % 64) + b"\n"
    (pairs / pair["mask"]).write_bytes(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header)
    return pairs


@pytest.mark.parametrize("shape", ["(4, 4294967296, 1073741824)", "(4, 18446744073709551615, 1)"])
@pytest.mark.parametrize("command", [["eval", "--predictor", "free"], ["fit"]])
def test_a_crafted_npy_shape_is_refused(placer, tmp_path, shape, command):
    pairs = crafted_pairs(tmp_path, shape)
    assert_refused(run(placer, *command, "--pairs", pairs), ".npy", "grid limits")


def test_a_full_stdout_is_an_error_not_a_bug(placer, tmp_path):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    for args in [["grammar"], ["exec", s, "--object", "nightstand", "--program", PROGRAM]]:
        with open("/dev/full", "w") as full:
            start = time.monotonic()
            p = subprocess.run([str(placer), *map(str, args)], stdout=full, stderr=subprocess.PIPE, timeout=60)
            p.seconds = time.monotonic() - start
        line = assert_refused(p, "standard output")
        assert "internal error" not in line, line


def test_an_allocation_that_fails_prints_one_line(placer, tmp_path):
    # Within the limits nothing allocates near this much; a memory cap makes a
    # 4000 x 4000 grid's first mask fail. One line naming the size, exit 2,
    # and no backtrace even where RUST_BACKTRACE asks for one.
    import resource

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (150 << 20, 150 << 20))

    big = dict(BEDROOM, floor=[[0, 0], [200, 0], [200, 200], [0, 200]], objects=[])
    s = write_scene(tmp_path / "big.json", big)
    p = subprocess.run([str(placer), "exec", str(s), "--object", "nightstand", "--program", PROGRAM,
                        "--resolution", "0.05", "--out", str(tmp_path / "m.npy")],
                       capture_output=True, timeout=120, preexec_fn=cap, env=os.environ | {"RUST_BACKTRACE": "1"})
    lines = [l for l in p.stderr.decode("utf-8", "replace").splitlines() if l.strip()]
    assert p.returncode == 2, lines
    assert len(lines) == 1, lines
    assert re.fullmatch(r"placer: error: out of memory: an allocation of [0-9]+ bytes failed", lines[0]), lines
    assert sorted(f.name for f in tmp_path.iterdir()) == ["big.json"]


@pytest.mark.parametrize("args,flag", [
    (["eval", "--predictor", "free", "--tolerance", "1e308"], "--tolerance"),
    (["eval", "--predictor", "free", "--tolerance", "1000"], "--tolerance"),
    (["fit", "--tolerance", "2"], "--tolerance"),
    (["fit", "--starts", "0"], "--starts"),
    (["fit", "--term-leaves", "1000"], "--term-leaves"),
    (["fit", "--refine-passes", "1000"], "--refine-passes"),
    (["bootstrap", "--iters", "100000", "--out", "OUT"], "--iters"),
    (["bootstrap", "--iters", "0", "--epochs", "0", "--out", "OUT"], "--epochs"),
    (["suggest", "S", "--object", "nightstand", "--search", "--search-samples", "100000"], "--search-samples"),
    (["serve", "--port", "0", "--deadline", "0"], "--deadline"),
    (["serve", "--port", "0", "--deadline", "3601"], "--deadline"),
])
def test_numeric_flags_outside_their_range_are_refused(placer, tmp_path, args, flag):
    s = write_scene(tmp_path / "s.json", BEDROOM)
    args = [s if a == "S" else tmp_path / "out" if a == "OUT" else a for a in args]
    assert_refused(run(placer, *args), flag)
    assert not (tmp_path / "out").exists()


def test_a_fifo_is_never_read(placer, tmp_path):
    fifo = tmp_path / "s.json"
    os.mkfifo(fifo)
    p = run(placer, "exec", fifo, "--object", "nightstand", "--program", PROGRAM)
    assert_refused(p, "s.json", "not a regular file")
    pairs = tmp_path / "pairs"
    pairs.mkdir()
    src = sorted((REPO / "data/default/pairs/val").glob("*.json"))[0]
    pair = json.loads(src.read_text())
    (pairs / src.name).write_text(json.dumps(pair))
    os.mkfifo(pairs / pair["mask"])
    assert_refused(run(placer, "eval", "--predictor", "free", "--pairs", pairs), pair["mask"], "not a regular file")


@pytest.mark.parametrize("part,field,value,needle", [
    ("classifier", "d_model", 2 ** 40, "model.d_model"),
    ("generator", "n_heads", 3, "does not divide"),
    ("generator", "d_ff", -5, "model.d_ff"),
])
def test_a_model_config_out_of_range_is_refused_at_load(placer, tmp_path, part, field, value, needle):
    model = model_copy(tmp_path)
    path = model / part / "config.json"
    config = json.loads(path.read_text())
    config["model"][field] = value
    path.write_text(json.dumps(config))
    s = write_scene(tmp_path / "s.json", BEDROOM)
    line = assert_refused(run(placer, "suggest", s, "--object", "nightstand", "--model", model), needle)
    assert "internal error" not in line, line


def peak_rss_mib(placer: Path, *args) -> tuple[subprocess.CompletedProcess, float]:
    """Runs placer under a fresh Python, whose only child it is: the peak RSS
    of its children is placer's own."""
    probe = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:], capture_output=True); "
             "sys.stderr.buffer.write(p.stderr); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); sys.exit(p.returncode)")
    p = subprocess.run([sys.executable, "-c", probe, str(placer), *map(str, args)], capture_output=True, timeout=300)
    return p, int(p.stdout.decode().split()[-1]) / 1024


def test_exec_batch_holds_one_mask_at_a_time(placer, tmp_path):
    # Each mask of this room is 4 x 3000 x 4000 cells: 46 MiB.
    room = {"format": "placer-scene/1", "floor": [[0, 0], [200, 0], [200, 150], [0, 150]], "objects": []}
    write_scene(tmp_path / "room.json", room)
    jobs = [{"id": f"j{k}", "scene": "room.json", "object": "nightstand", "program": PROGRAM} for k in range(16)]
    jobs_path = jobs_file(tmp_path / "jobs.jsonl", jobs)
    p, peak = peak_rss_mib(placer, "exec-batch", "--jobs", jobs_path, "--out-dir", tmp_path / "out")
    assert p.returncode == 0, p.stderr
    assert len(list((tmp_path / "out").iterdir())) == 16
    # Sixteen held at once would be 16 x 46 MiB, over 700 MiB.
    assert peak < 400, peak


@pytest.mark.parametrize("command", ["exec", "suggest"])
def test_many_thin_rotated_objects_on_the_largest_floor_are_fast(placer, tmp_path, command):
    objects = [{"category": "chair", "size": [0.1, 250.0], "position": [5 + 0.78 * k, 102.4], "heading": 45.0}
               for k in range(256)]
    s = write_scene(tmp_path / "s.json", {"format": "placer-scene/1",
                                          "floor": [[0, 0], [204.8, 0], [204.8, 204.8], [0, 204.8]],
                                          "objects": objects})
    extra = ["--program", PROGRAM] if command == "exec" else []
    p = run(placer, command, s, "--object", "nightstand", *extra, "--png", tmp_path / "p.png")
    assert p.returncode == 0, p.stderr
    assert p.seconds < SECONDS, p.seconds
