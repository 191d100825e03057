"""One placement request, three ways in: the same scene, object and size
through the command line, `placer serve`'s API and the Python package give
the same program and the same mask, suggested or executed, since all three
hand one request to the same `suggest` and `exec` with the model's own
category table (crates/placer-infer/src/request.rs).

The Python half runs where the package is built (scripts/test.sh builds it
into .venv); the API half starts `placer serve` on a free port."""

from __future__ import annotations

import base64
import json
import subprocess
import urllib.error
import urllib.request

import numpy as np
import pytest

from _paths import REPO
from test_cli_data import run

SCENES = sorted((REPO / "fixtures/scenes").glob("*.json"))
# A category of each room type, at its mean size and at a given one.
REQUESTS = [("nightstand", None), ("armchair", (0.8, 0.7)), ("dining_chair", None), ("chair", (0.5, 0.5))]
PROGRAM = "or(and(attach(wall0,up),align(wall0)),face(obj1))"
# Refused in the dining room: its obj1, the table, holds no humans.
REFUSED = "or(attach(wall0,up),reachable_by_arm(obj1,down))"
WAYS = ["api", "python"]


@pytest.fixture(scope="module")
def api(placer):
    p = subprocess.Popen([str(placer), "serve", "--port", "0"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        assert line.startswith("placer serve: http://127.0.0.1:"), line + p.stderr.read()
        url = line.split()[-1].rstrip("/")

        def post(endpoint: str, body: dict) -> dict:
            request = urllib.request.Request(f"{url}{endpoint}", data=json.dumps(body).encode(),
                                             headers={"Content-Type": "application/json"})
            try:
                with urllib.request.urlopen(request, timeout=120) as reply:
                    return json.loads(reply.read())
            except urllib.error.HTTPError as e:
                assert e.code == 400, e
                return json.loads(e.read())

        yield post
    finally:
        p.kill()
        p.wait()


def cli(placer, tmp_path, command: str, scene, category: str, size, *extra: str):
    """The program and the mask of `placer suggest` / `exec` for the request."""
    out = tmp_path / "cli.npy"
    size_args = ["--size", *map(str, size)] if size else []
    p = run(placer, command, str(scene), "--object", category, *size_args, *extra,
            "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)["program"], np.load(out).astype(bool)


def other_way(way: str, api, command: str, scene, category: str, size):
    """The program and the mask of the same request through the API or Python."""
    if way == "api":
        body = {"scene": json.loads(scene.read_text()), "object": category}
        if size:
            body["size"] = list(size)
        if command == "exec":
            body["program"] = PROGRAM
        a = api(f"/api/{command}", body)
        shape = a["mask"]["shape"]
        mask = np.frombuffer(base64.b64decode(a["mask"]["base64"]), dtype=np.uint8).reshape(shape)
        return a["program"], mask.astype(bool)
    P = pytest.importorskip("placer", reason="the Python package is not built (scripts/test.sh builds it)")
    if command == "exec":
        r = P.execute(scene, PROGRAM, category, size=size)
    else:
        r = P.suggest(scene, category, size=size)
    return r.program, r.mask


@pytest.mark.parametrize("way", WAYS)
@pytest.mark.parametrize("command", ["suggest", "exec"])
@pytest.mark.parametrize("category,size", REQUESTS, ids=lambda r: str(r))
@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_every_way_in_gives_the_cli_program_and_mask(placer, api, tmp_path, scene, category, size,
                                                     command, way):
    extra = ("--program", PROGRAM) if command == "exec" else ()
    program, mask = cli(placer, tmp_path, command, scene, category, size, *extra)
    their_program, their_mask = other_way(way, api, command, scene, category, size)
    assert their_program == program
    assert their_mask.shape == mask.shape
    assert np.array_equal(their_mask, mask), f"{int((their_mask != mask).sum())} cells differ"


@pytest.mark.parametrize("way", WAYS)
def test_every_way_in_refuses_a_bad_program_with_the_cli_line(placer, api, way):
    scene = REPO / "fixtures/scenes/clockwise-dining.json"
    p = run(placer, "exec", str(scene), "--object", "chair", "--program", REFUSED)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().removeprefix("placer: error: ")
    assert line.startswith(REFUSED + ": reachable_by_arm"), line
    if way == "api":
        body = {"scene": json.loads(scene.read_text()), "object": "chair", "program": REFUSED}
        assert api("/api/exec", body) == {"error": line}
    else:
        P = pytest.importorskip("placer", reason="the Python package is not built (scripts/test.sh builds it)")
        with pytest.raises(P.PlacerError) as e:
            P.execute(scene, REFUSED, "chair")
        assert str(e.value) == line
