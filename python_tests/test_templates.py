"""The shipped model joins counted templates with its answer
(models/default/templates.json): for a category it names, what `suggest`
answers is, cell for cell, the model's own answer joined ("instead",
"both", "either") with the templates bound in the scene and run by the
NumPy reference, and the program it prints executes to that mask; a
templates file that names what the model does not know is refused in
one line; and the search held to the templates (`search.template_share`)
adds no cell outside where they bound the answer."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

import reference_executor as R
from _paths import REPO
from test_hostile import SECONDS, circle_floor, write_scene
from test_hostile import run as timed_run
from test_vote import run, suggest

sys.path.insert(0, str(REPO / "tools"))
import specific_bindings as SB  # noqa: E402
import templates as T  # noqa: E402

SHIPPED = REPO / "models/default"


def without_templates(tmp) -> "Path":  # noqa: F821
    d = tmp / "model"
    shutil.copytree(SHIPPED, d, ignore=shutil.ignore_patterns("templates.json", "metrics.jsonl"))
    return d


def bound_mask(entry: dict, pair: dict, categories, specific: bool | None = None) -> np.ndarray | None:
    """The templates' mask in the pair's room, by the NumPy reference; with
    `specific` (default: the entry's own), only the held terms no held
    conjunction of their leaves and more narrows."""
    kept = [(t["program"], tuple(t["kinds"]), t["pieces"]) for t in entry["templates"]]
    checked = T.checker(pair["scene"], categories)
    q = pair["query"]

    def execute(program):
        return R.execute(pair["scene"], program, q["size"], categories, pair["resolution"], category=q["category"])

    if not (entry.get("specific", False) if specific is None else specific):
        program = T.bind_all(kept, pair["scene"], checked)
        return None if program is None else execute(program)
    terms = T.bound_terms(kept, pair["scene"], checked)
    return SB.held_union(terms, [execute(t) for t in terms], specific=True)


def test_the_shipped_answer_joins_the_model_with_its_bound_templates(placer, tmp_path, categories):
    entries = json.loads((SHIPPED / "templates.json").read_text())["categories"]
    model = without_templates(tmp_path)
    joins, changed = set(), 0
    for f in sorted((REPO / "data/default/pairs/val").glob("*.json")):
        pair = json.loads(f.read_text())
        entry = entries.get(pair["query"]["category"])
        if entry is None or len(joins) == 3 and changed >= 6:
            continue
        own, _ = suggest(placer, tmp_path, pair, model, "own")
        shipped, program = suggest(placer, tmp_path, pair, None, "shipped")
        t = bound_mask(entry, pair, categories)
        want = own if t is None else {"instead": t, "both": own & t, "either": own | t}[entry["join"]]
        assert (shipped == want).all(), f"{f.name}: {entry['join']}"
        joins.add(entry["join"])
        changed += bool((shipped != own).any())
        again = tmp_path / "again.npy"
        q = pair["query"]
        e = run(placer, "exec", str(tmp_path / "scene.json"), "--object", q["category"], "--size",
                *map(str, q["size"]), "--resolution", str(pair["resolution"]), "--program", program,
                "--out", str(again))
        assert e.returncode == 0, e.stderr
        assert (np.load(again).astype(bool) == shipped).all(), program
    assert {"instead", "both"} <= joins and changed > 0, (joins, changed)


def test_a_specific_category_answers_with_its_most_specific_bindings(placer, tmp_path, categories):
    """Corner side tables are marked `specific`: the shipped answer is the
    model's `and` the held bound terms that no held conjunction of their
    leaves and more narrows, cell for cell, and differs from the answer of
    every held term in some room."""
    entry = json.loads((SHIPPED / "templates.json").read_text())["categories"]["corner_side_table"]
    assert entry.get("specific") is True and entry["join"] == "both"
    model = without_templates(tmp_path)
    narrowed = 0
    for f in sorted((REPO / "data/default/pairs/val").glob("*.json")):
        pair = json.loads(f.read_text())
        if pair["query"]["category"] != "corner_side_table":
            continue
        own, _ = suggest(placer, tmp_path, pair, model, "own")
        shipped, _ = suggest(placer, tmp_path, pair, None, "shipped")
        t = bound_mask(entry, pair, categories)
        want = own if t is None else own & t
        assert (shipped == want).all(), f.name
        every = bound_mask(entry, pair, categories, specific=False)
        narrowed += every is not None and bool(((own & every) != want).any())
    assert narrowed > 0


def test_templates_of_what_the_model_does_not_know_are_refused(placer, tmp_path):
    model = without_templates(tmp_path)
    pair = json.loads(sorted((REPO / "data/default/pairs/val").glob("*.json"))[0].read_text())
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(pair["scene"]))
    one = {"program": "attach({0},up)", "kinds": ["wall"], "pieces": 1}
    for doc, needle in [
        ({"format": "placer-templates/1", "categories": {"spaceship": {"join": "both", "templates": [one]}}},
         "unknown category"),
        ({"format": "placer-templates/1",
          "categories": {"desk": {"join": "both", "templates": [one | {"kinds": ["moon"]}]}}}, "unknown kind"),
        ({"format": "placer-templates/2", "categories": {}}, "format"),
    ]:
        (model / "templates.json").write_text(json.dumps(doc))
        p = run(placer, "suggest", str(scene), "--object", "desk", "--model", str(model))
        assert p.returncode == 2, p.stderr
        assert needle in p.stderr and "templates.json" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_a_naive_program_becomes_a_template_of_its_kinds():
    objects = [{"category": "door"}, {"category": "double_bed"}]
    text, kinds = T.template("and(and(attach(wall1,up),attach(obj1,left)),align(obj1))", objects)
    assert (text, kinds) == ("and(and(attach({0},up),attach({1},left)),align({1}))", ("wall", "double_bed"))
    scene = {"floor": [[0, 0], [4, 0], [4, 3], [0, 3]],
             "objects": objects + [{"category": "double_bed"}]}
    bound = T.bind_all([(text, kinds, 1)], scene, lambda _: True)
    # Four walls, two beds; the printed `or` is balanced and parses.
    assert R.parse_program(bound) is not None and bound.count("attach(wall") == 8
    two_walls = T.bind_all([("and(attach({0},up),attach({1},up))", ("wall", "wall"), 1)], scene, lambda _: True)
    # Pairs of distinct walls, each once: (wall1, wall0) is the term of (wall0, wall1).
    assert two_walls.count("and(") == 6
    permuted = T.bind_all([("and(and(far({0}),far({1})),far({2}))", ("wall",) * 3, 1)], scene, lambda _: True)
    assert permuted.count("and(and(") == 4  # far from three of the four walls


def test_the_tool_writes_only_what_beats_the_model_and_placer_reads_it(placer, tmp_path):
    """tools/templates.py on the embedded sample: every category it writes
    gained on the pairs it chose on, and the file it writes is one a model
    folder loads."""
    naive = tmp_path / "naive.jsonl"
    e = run(placer, "extract", "--data", str(REPO / "data/default"), "--out", str(naive))
    assert e.returncode == 0, e.stderr
    model = without_templates(tmp_path)
    out = tmp_path / "templates.json"
    p = subprocess.run([sys.executable, str(REPO / "tools/templates.py"), "--naive", str(naive),
                        "--scenes", str(REPO / "data/default/scenes/train.jsonl"),
                        "--pairs", str(REPO / "data/default/pairs/val"), "--model", str(model),
                        "--out", str(out), "--categories", str(REPO / "data/default/categories.json"),
                        "--placer", str(placer), "--shares", "0.02,0.1",
                        "--baseline", str(REPO / "data/default/pairs/val")],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    alone = [l for l in p.stdout.splitlines() if l.startswith("templates alone")]
    assert alone and " all " in alone[-1] and 0 < float(alone[-1].split("F1 ")[1].split()[0]) < 1, p.stdout
    written = json.loads(out.read_text())["categories"]
    choice = json.loads(out.with_suffix(".choice.json").read_text())
    assert written and set(written) == set(choice["chosen"])
    for cat, c in choice["chosen"].items():
        opts = choice["options"][cat]
        assert opts[f"{c['join']}@0@{c['share']}"][0] > opts["model@None@None"][0], cat
        assert written[cat]["join"] == c["join"] and written[cat]["templates"]
    shutil.copy(out, model / "templates.json")
    pair = json.loads(sorted((REPO / "data/default/pairs/val").glob("*.json"))[0].read_text())
    (tmp_path / "scene.json").write_text(json.dumps(pair["scene"]))
    s = run(placer, "suggest", str(tmp_path / "scene.json"), "--object", next(iter(written)), "--model", str(model))
    assert s.returncode == 0, s.stderr
    # A model folder that already joins templates is not chosen on.
    again = subprocess.run([sys.executable, str(REPO / "tools/templates.py"), "--naive", str(naive),
                            "--scenes", str(REPO / "data/default/scenes/train.jsonl"),
                            "--pairs", str(REPO / "data/default/pairs/val"), "--model", str(model),
                            "--out", str(tmp_path / "again.json")], capture_output=True, text=True)
    assert again.returncode != 0 and "already holds templates.json" in again.stderr


def test_a_later_sets_option_that_lowers_the_veto_rooms_hit_gives_way(monkeypatch, capsys):
    """tools/templates.py's veto: a category whose option comes from the
    second template set and lowers its leave-one-out hit on the veto rooms
    takes the first set's option; one that does not lower it, and one of
    the first set, stay."""
    cats = ("desk", "tv_stand", "chair")
    scenes = {"s": {"objects": [{"category": c} for c in cats]}}
    rows = [("s", i, "and(attach(wall0,up),align(wall0))") for i in range(3)]
    counts = [T.TemplateSet(name, rows, scenes, 0.0) for name in ("paper.jsonl", "v2.jsonl")]
    chosen = {"desk": ("both", 1, 0.1), "tv_stand": ("either", 1, 0.1), "chair": ("instead", 0, 0.1)}
    first = {"desk": ("instead", 0, 0.2), "tv_stand": None, "chair": ("instead", 0, 0.1)}

    def hits(args, doc, tmp):
        ours = doc["categories"].get("desk", {}).get("join") == "both"
        return {"desk": 0.4 if ours else 0.6, "tv_stand": 0.5 if ours else 0.5, "chair": 0.9}

    monkeypatch.setattr(T, "loo_hits", hits)

    class Args:
        veto = "rooms.jsonl"

    out = T.veto(Args, counts, chosen, first)
    assert out == {"desk": ("instead", 0, 0.2), "tv_stand": ("either", 1, 0.1), "chair": ("instead", 0, 0.1)}
    assert "desk: both of v2.jsonl vetoed" in capsys.readouterr().out


def test_band_facts_say_how_far_a_piece_stands_and_fit_one_band():
    """tools/band_facts.py: a sofa with its back 1.0 m off the south wall
    and a table clear of every wall give the facts they stand in; a
    template's band is fitted on its holders, less a quantile at each end,
    and its bound mask holds each holder's own placement."""
    import band_facts as B

    floor = [[0, 0], [5, 0], [5, 4], [0, 4]]
    sofa = {"category": "multi_seat_sofa", "size": [2.0, 0.9], "position": [2.5, 1.45], "heading": 0.0}
    table = {"category": "dining_table", "size": [1.2, 0.8], "position": [2.5, 2.8], "heading": 90.0}
    against = {"category": "bookshelf", "size": [1.0, 0.4], "position": [1.0, 3.8], "heading": 180.0}
    sc = R.load_scene({"floor": floor, "objects": [sofa, table, against]}, {})
    # The sofa's back is to the south wall (wall0), and it touches none.
    assert B.facts(sc, 0) == ["and(gap(wall0,0.97,1.03),align(wall0))",
                              "and(and(and(gap(wall0,0.97,inf),gap(wall1,1.47,inf)),gap(wall2,2.07,inf)),"
                              "gap(wall3,1.47,inf))"]
    # The table faces east, as the west wall (wall3) does, but 2.1 m off it.
    clear = B.facts(sc, 1)
    assert clear == ["and(and(and(gap(wall0,2.17,inf),gap(wall1,2.07,inf)),gap(wall2,0.57,inf)),gap(wall3,2.07,inf))"]
    assert B.facts(sc, 2) == []  # against the north wall: attach's, not a band's
    # Its side against the west wall, its back 0.9 m off the south one: the
    # west wall places it, so the south wall's gap is no fact.
    side_on = {"category": "desk", "size": [1.2, 0.6], "position": [0.65, 1.2], "heading": 0.0}
    assert B.facts(R.load_scene({"floor": floor, "objects": [side_on]}, {}), 0) == []
    text, band = B.generalised(T.template(B.facts(sc, 0)[0], [sofa])[0])
    assert (text, band) == ("and(gap({0},~,~),align({0}))", (97, 103))
    held = [(lo, lo + 1) for lo in range(79, 120)] + [(30, 31)]
    assert B.fit(text, held, 0.0) == "and(gap({0},0.30,1.20),align({0}))"
    assert B.fit(text, held, 0.05) == "and(gap({0},0.80,1.18),align({0}))"
    assert B.fit("gap({0},~,inf)", [(70, None), (150, None)], 0.0) == "gap({0},0.70,inf)"
    for i, fact in ((0, B.facts(sc, 0)[0]), (0, B.facts(sc, 0)[1]), (1, clear[0])):
        piece = [sofa, table][i]
        text, band = B.generalised(T.template(fact, [piece])[0])
        fitted = B.fit(text, [band], 0.0)
        bound = T.bind_all([(fitted, ("wall",) * fitted.count("{"), 1)], {"floor": floor, "objects": []},
                           lambda _: True)
        m = R.execute({"floor": floor, "objects": []}, bound, piece["size"], {})
        grid = R.make_grid(R.load_scene({"floor": floor, "objects": []}, {}))
        j, r = np.abs(grid.xc - piece["position"][0]).argmin(), np.abs(grid.yc - piece["position"][1]).argmin()
        assert m[round(piece["heading"] / 90) % 4, r, j], (fact, bound)


@pytest.mark.parametrize("category", ["bookshelf", "corner_side_table"])
def test_templates_bind_fast_in_a_room_of_many_walls_and_pieces(placer, tmp_path, category):
    """The shipped templates of three variables (two walls and a piece of
    the query's own kind) in a 250-wall room of 250 such pieces."""
    room = circle_floor(250)
    room["objects"] = [{"category": category, "size": [0.1, 0.1],
                        "position": [5 + 2.5 * math.cos(k / 40), 5 + 2.5 * math.sin(k / 40)], "heading": 0.0}
                       for k in range(250)]
    s = write_scene(tmp_path / "s.json", room)
    p = timed_run(placer, "suggest", s, "--object", category, "--size", "0.4", "0.3", "--json")
    assert p.returncode in (0, 2), p.stderr
    assert p.seconds < SECONDS, p.seconds


def test_search_step_holds_proposals_to_the_bound_templates(placer, tmp_path, categories):
    """With `search.template_share` 1, every cell a step's target adds to
    its naive program lies where its category's templates bound the
    answer ("instead" or "both"), by the NumPy reference; without it
    some do not. A model without templates.json is refused in one line."""
    entries = json.loads((SHIPPED / "templates.json").read_text())["categories"]
    pairs_dir = REPO / "data/default/pairs/val"
    config = json.loads((SHIPPED / "config.json").read_text())
    outside = {}
    for share in (None, 1.0):
        if share is not None:
            config["search"]["template_share"] = share
        cfg = tmp_path / f"config-{share}.json"
        cfg.write_text(json.dumps(config))
        programs = tmp_path / f"targets-{share}.jsonl"
        p = run(placer, "search-step", "--model", str(SHIPPED), "--config", str(cfg), "--pairs", str(pairs_dir),
                "--steps", "2", "--programs", str(programs))
        assert p.returncode == 0, p.stderr
        rows = [json.loads(line) for line in programs.read_text().splitlines()]
        naive = {r["pair"]: r["program"] for r in rows if r["step"] == 0}
        held, outside[share] = 0, 0
        for r in rows:
            entry = entries.get(r["category"])
            if r["step"] != 2 or entry is None or entry["join"] == "either" or r["program"] == naive[r["pair"]]:
                continue
            pair = json.loads((pairs_dir / f"{r['pair']}.json").read_text())
            region = bound_mask(entry, pair, categories)
            if region is None:
                continue
            q = pair["query"]

            def execute(program):
                return R.execute(pair["scene"], program, q["size"], categories, pair["resolution"],
                                 category=q["category"])

            added = execute(r["program"]) & ~execute(naive[r["pair"]])
            held += 1
            outside[share] += int((added & ~region).any())
        assert held > 0, share
    assert outside[1.0] == 0 and outside[None] > 0, outside
    p = run(placer, "search-step", "--model", str(without_templates(tmp_path)), "--config", str(cfg), "--steps", "0")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "templates.json" in p.stderr, p.stderr
    config["search"]["template_share"] = 80
    cfg.write_text(json.dumps(config))
    p = run(placer, "search-step", "--config", str(cfg), "--steps", "0")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "template_share" in p.stderr, p.stderr


def test_search_step_admits_what_the_added_templates_hold(placer, tmp_path):
    """With `search.template_admission`, a proposal the classifier turns
    down is still taken where its judged cells lie in the cells its
    category's `either` templates add: with a threshold almost nothing
    passes, only pairs of those categories change, and only with it. The
    setting without templates is refused in one line."""
    entries = json.loads((SHIPPED / "templates.json").read_text())["categories"]
    either = {c for c, e in entries.items() if e["join"] == "either"}
    config = json.loads((SHIPPED / "config.json").read_text())
    config["search"]["threshold_quantile"] = 1.0
    changed = {}
    for admission in (None, 1e-6):
        if admission is not None:
            config["search"]["template_admission"] = admission
        cfg = tmp_path / f"config-{admission}.json"
        cfg.write_text(json.dumps(config))
        programs = tmp_path / f"targets-{admission}.jsonl"
        p = run(placer, "search-step", "--model", str(SHIPPED), "--config", str(cfg), "--steps", "1",
                "--programs", str(programs))
        assert p.returncode == 0, p.stderr
        rows = [json.loads(line) for line in programs.read_text().splitlines()]
        naive = {r["pair"]: r["program"] for r in rows if r["step"] == 0}
        changed[admission] = {(r["pair"], r["category"], r["program"]) for r in rows
                              if r["step"] == 1 and r["program"] != naive[r["pair"]]}
    admitted = changed[1e-6] - changed[None]
    assert admitted and all(c in either for _, c, _ in admitted), admitted
    assert {x for x in changed[1e-6] if x[1] not in either} == {x for x in changed[None] if x[1] not in either}
    p = run(placer, "search-step", "--model", str(without_templates(tmp_path)), "--config", str(cfg), "--steps", "0")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "template_admission" in p.stderr and "templates.json" in p.stderr, p.stderr
