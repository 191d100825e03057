"""Property tests of the binary: generated scenes, programs and argument
sets, often hostile, thrown at `exec`, `suggest` and `exec-batch`. Whatever
comes in: exit 0 or 2; on 2 exactly one stderr line and no output left
behind; inputs never changed; every call within a time bound. Seeded
(derandomised), so a failure reproduces."""

from __future__ import annotations

import json
import subprocess
import tempfile
import time
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

SECONDS = 20.0

def mostly(plain, rare, one_in=20):
    """`plain`, and `rare` about once in `one_in` draws."""
    return st.sampled_from([False] * (one_in - 1) + [True]).flatmap(lambda r: rare if r else plain)


# Mostly plausible values, with the hostile ones mixed in often enough to
# hit every refusal path.
extremes = st.sampled_from([0.0, -1.0, 1e-300, 1e308, -1e39, 5e4, float("nan"), float("inf")])
coords = mostly(st.floats(0.2, 3.8), extremes)
lengths = mostly(st.floats(0.1, 2.0), extremes)
headings = mostly(st.sampled_from([0.0, 90.0, 180.0, 270.0, 37.5, -90.0]), extremes)
categories = mostly(st.sampled_from(["door", "double_bed", "nightstand", "sofa", "chair", "desk"]),
                    st.sampled_from(["spaceship", ""]))
objects = st.fixed_dictionaries({
    "category": categories,
    "size": st.lists(lengths, min_size=2, max_size=2),
    "position": st.lists(coords, min_size=2, max_size=2),
    "heading": headings,
})
floors = mostly(
    st.sampled_from([[[0, 0], [4, 0], [4, 3], [0, 3]], [[0, 0], [5, 0], [5, 2], [2, 2], [2, 4], [0, 4]],
                     [[0, 0], [0, 3], [4, 3], [4, 0]]]),
    st.lists(st.lists(st.one_of(st.floats(-5, 5), extremes), min_size=2, max_size=2), max_size=8),
    one_in=5,
)
scenes = st.fixed_dictionaries({"format": st.just("placer-scene/1"), "floor": floors,
                                "objects": st.lists(objects, max_size=4)})

sided = st.builds(lambda k, r, d: f"{k}({r},{d})", st.sampled_from(["attach", "reachable_by_arm"]),
                  st.sampled_from(["wall0", "wall1", "wall2", "wall3", "obj0", "obj1", "obj5"]),
                  st.sampled_from(["up", "down", "left", "right"]))
unsided = st.builds(lambda k, r: f"{k}({r})", st.sampled_from(["align", "face"]),
                    st.sampled_from(["wall0", "wall2", "obj0", "obj1", "wall9"]))
garbage_leaf = st.builds(lambda k, r, n, d: f"{k}({r}{n}{d})",
                         st.sampled_from(["attach", "face", "hover"]), st.sampled_from(["wall", "obj", "x"]),
                         st.integers(0, 99), st.sampled_from([",up", ",null", ",sideways", ""]))
leaf = mostly(st.one_of(sided, unsided), garbage_leaf, one_in=10)
programs = mostly(
    st.recursive(leaf, lambda inner: st.builds(lambda op, a, b: f"{op}({a},{b})",
                                               mostly(st.sampled_from(["and", "or"]), st.just("xor")), inner, inner),
                 max_leaves=8),
    st.text(max_size=40),
    one_in=8,
)
flag_values = st.sampled_from(["0.05", "0.1", "0.013", "0", "-1", "nan", "1e308", "abc"])
extra_flags = mostly(st.just([]),
                     st.lists(st.tuples(st.sampled_from(["--resolution", "--overlap-tolerance"]), flag_values),
                              max_size=2), one_in=4)
objects_to_place = mostly(st.sampled_from(["nightstand", "wardrobe", "chair"]),
                          st.sampled_from(["door", "spaceship"]), one_in=8)
sizes = mostly(st.none(), st.tuples(st.sampled_from(["0.5", "1.2", "0", "-1", "nan", "1e308"]),
                                    st.sampled_from(["0.5", "0.4", "1e-9", "abc"])), one_in=4)


def serialise(scene) -> str:
    # NaN and infinity as a hostile file would write them (not valid JSON).
    return json.dumps(scene, allow_nan=True)


def call(placer, args, folder: Path):
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    start = time.monotonic()
    p = subprocess.run([str(placer), *args], capture_output=True, timeout=120)
    seconds = time.monotonic() - start
    assert p.returncode in (0, 2), (args, p.returncode, p.stderr)
    event(f"{args[0]} exit {p.returncode}")
    assert seconds < SECONDS, (args, seconds)
    for path, content in before.items():
        assert path.read_bytes() == content, f"input {path} changed"
    if p.returncode == 2:
        lines = [l for l in p.stderr.decode("utf-8", "replace").splitlines() if l.strip()]
        assert len(lines) == 1, (args, p.stderr)
        assert b"panicked" not in p.stderr and b"RUST_BACKTRACE" not in p.stderr
        after = {q for q in folder.rglob("*")}
        assert after == set(before), f"left behind: {after - set(before)}"
    return p


def placement_args(folder, scene, program, obj, size, flags, png):
    s = folder / "scene.json"
    s.write_text(serialise(scene))
    args = [str(s), "--object", obj, "--out", str(folder / "mask.npy")]
    if program is not None:
        args += ["--program", program]
    if size is not None:
        args += ["--size", *size]
    for f, v in flags:
        args += [f, v]
    if png:
        args += ["--png", str(folder / "picture.png")]
    return args


@settings(max_examples=300, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(scene=scenes, program=programs, obj=objects_to_place, size=sizes, flags=extra_flags, png=st.booleans())
def test_exec_exits_0_or_2_and_leaves_nothing_behind(placer, scene, program, obj, size, flags, png):
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        call(placer, ["exec", *placement_args(folder, scene, program, obj, size, flags, png)], folder)


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(scene=scenes, obj=objects_to_place, size=sizes, flags=extra_flags, png=st.booleans())
def test_suggest_exits_0_or_2_and_leaves_nothing_behind(placer, scene, obj, size, flags, png):
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        call(placer, ["suggest", *placement_args(folder, scene, None, obj, size, flags, png)], folder)


ids = mostly(st.sampled_from(["a", "b", "c", "d", "ok-1"]),
             st.one_of(st.sampled_from(["../x", ".hidden", "", "x" * 250, "n\u0000ul"]), st.text(max_size=12)),
             one_in=6)
jobs = st.lists(st.fixed_dictionaries({"id": ids, "scene": scenes, "object": objects_to_place,
                                       "program": programs}), min_size=1, max_size=3)


@settings(max_examples=100, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(batch=jobs)
def test_exec_batch_writes_all_masks_or_none(placer, batch):
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        f = folder / "jobs.jsonl"
        f.write_text("".join(serialise(j) + "\n" for j in batch))
        out = folder / "out"
        p = call(placer, ["exec-batch", "--jobs", str(f), "--out-dir", str(out)], folder)
        if p.returncode == 0:
            assert sorted(x.name for x in out.iterdir()) == sorted(f"{j['id']}.npy" for j in batch)
