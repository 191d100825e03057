"""Bad input to the data and model commands: one line on stderr, exit 2,
no panic, no output file left behind."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _paths import REPO


def run(placer: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(placer), *args], capture_output=True, text=True, timeout=120)


def assert_one_line_error(p: subprocess.CompletedProcess, *needles: str) -> None:
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, p.stderr
    assert "panicked" not in p.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def make_dataset(root: Path) -> Path:
    d = root / "ds"
    (d / "scenes").mkdir(parents=True)
    shutil.copy(REPO / "data/default/categories.json", d / "categories.json")
    lines = (REPO / "data/default/scenes/train.jsonl").read_text().splitlines()[:5]
    (d / "scenes/train.jsonl").write_text("\n".join(lines) + "\n")
    (d / "scenes/val.jsonl").write_text(lines[0] + "\n")
    return d


def test_missing_dataset_file(placer, tmp_path):
    d = make_dataset(tmp_path)
    (d / "scenes/val.jsonl").unlink()
    out = tmp_path / "programs.jsonl"
    p = run(placer, "extract", "--data", str(d), "--out", str(out))
    assert_one_line_error(p, "val.jsonl", "missing")
    assert not out.exists()


def test_bad_json_line_stops_or_is_skipped(placer, tmp_path):
    d = make_dataset(tmp_path)
    train = d / "scenes/train.jsonl"
    lines = train.read_text().splitlines()
    lines.insert(2, "{\"floor\": [[0, 0], [1")
    train.write_text("\n".join(lines) + "\n")
    out = tmp_path / "programs.jsonl"
    p = run(placer, "extract", "--data", str(d), "--out", str(out))
    assert_one_line_error(p, "train.jsonl:3")
    assert not out.exists()
    p = run(placer, "extract", "--data", str(d), "--out", str(out), "--bad-lines", "skip", "--json")
    assert p.returncode == 0, p.stderr
    assert "skipped 1 malformed lines" in p.stderr
    stats = json.loads(p.stdout)
    assert stats["contains_original"] >= 0.99
    assert len(out.read_text().splitlines()) == stats["extracted"] > 0


def test_mask_shape_mismatch(placer, tmp_path):
    pairs = tmp_path / "pairs"
    pairs.mkdir()
    src = REPO / "data/default/pairs/val/bedroom-val-0000.json"
    meta = json.loads(src.read_text())
    (pairs / src.name).write_text(src.read_text())
    np.save(pairs / meta["mask"], np.zeros((4, 3, 3), dtype=np.uint8))
    p = run(placer, "eval", "--pairs", str(pairs), "--predictor", "free")
    assert_one_line_error(p, "mask is [4, 3, 3]")


def test_eval_free_on_embedded_pairs(placer):
    p = run(placer, "eval", "--predictor", "free", "--json")
    assert p.returncode == 0, p.stderr
    table = json.loads(p.stdout)
    assert table["rows"][-1]["room_type"] == "all"
    assert table["rows"][-1]["recall"] == 1.0


@pytest.mark.parametrize("model", ["missing", "truncated", "other-version"])
def test_bad_model_folder(placer, tmp_path, model):
    m = tmp_path / "model"
    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    if model != "missing":
        (m / "generator").mkdir(parents=True)
        shutil.copy(REPO / "data/default/categories.json", m / "categories.json")
        if model == "truncated":
            (m / "generator/config.json").write_text("{\"format_version\": 1, \"kin")
        else:
            (m / "generator/config.json").write_text(json.dumps({"format_version": 999, "kind": "generator"}))
        (m / "generator/model.bpk").write_bytes(b"\0" * 10)
    out = tmp_path / "mask.npy"
    p = run(placer, "suggest", str(scene), "--object", "nightstand", "--model", str(m), "--out", str(out))
    assert_one_line_error(p, "model")
    assert not out.exists()


def test_suggest_with_the_shipped_model(placer, tmp_path):
    """The model inside the binary writes a program whose mask holds the
    options it reports, and the mask file matches `exec` of that program."""
    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    out = tmp_path / "suggest.npy"
    p = run(placer, "suggest", str(scene), "--object", "wardrobe", "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    mask = np.load(out)
    assert list(mask.shape) == s["shape"]
    assert mask.sum() == s["total"] > 0
    assert [int(mask[k].sum()) for k in range(4)] == s["counts"]
    again = tmp_path / "exec.npy"
    e = run(placer, "exec", str(scene), "--object", "wardrobe", "--program", s["program"], "--out", str(again))
    assert e.returncode == 0, e.stderr
    assert (np.load(again) == mask).all()
    for pl in s["placements"]:
        k = int(round(pl["heading"] / 90)) % 4
        x0, y0 = 0.0, 0.0
        j = int((pl["position"][0] - x0) / 0.05)
        i = int((pl["position"][1] - y0) / 0.05)
        assert mask[k, i, j] == 1


@pytest.mark.parametrize("command", [
    ["suggest", str(REPO / "fixtures/scenes/rect-bedroom.json"), "--object", "nightstand"],
    ["eval", "--predictor", "model"],
])
def test_categories_flag_is_refused_where_the_model_decides(placer, tmp_path, command):
    """A model brings its category table: `--categories` is refused, never
    silently ignored (a missing file would otherwise pass unnoticed)."""
    out = tmp_path / "mask.npy"
    extra = ["--out", str(out)] if command[0] == "suggest" else []
    p = run(placer, *command, *extra, "--categories", str(tmp_path / "no-such.json"))
    assert_one_line_error(p, "--categories")
    assert not out.exists()


def test_eval_naive_reads_the_categories_flag(placer, tmp_path):
    p = run(placer, "eval", "--predictor", "naive", "--categories", str(tmp_path / "no-such.json"))
    assert_one_line_error(p, "no-such.json")


def test_fit_finds_programs_whose_masks_score_what_it_reports(placer, tmp_path):
    """`placer fit`: every pair gets a program; executing it with `exec`
    and scoring it with the independent NumPy metric gives the F1 reported."""
    import reference_metric as M

    p = run(placer, "fit", "--json")
    assert p.returncode == 0, p.stderr
    report = json.loads(p.stdout)
    assert report["grammar"] == "paper" and report["rows"][-1]["room_type"] == "all"
    assert len(report["pairs"]) == 40
    assert 0.5 < report["rows"][-1]["f1"] <= 1.0
    pairs_dir = REPO / "data/default/pairs/val"
    for found in report["pairs"][:6]:
        pair = json.loads((pairs_dir / f"{found['pair']}.json").read_text())
        scene = tmp_path / "scene.json"
        scene.write_text(json.dumps(pair["scene"]))
        out = tmp_path / "m.npy"
        e = run(placer, "exec", str(scene), "--object", pair["query"]["category"], "--size",
                *map(str, pair["query"]["size"]), "--resolution", str(pair["resolution"]),
                "--program", found["program"], "--out", str(out))
        assert e.returncode == 0, e.stderr
        truth = np.load(pairs_dir / pair["mask"]).astype(bool)
        s = M.score_pair(pair, np.load(out).astype(bool), truth)
        assert abs(s.f1 - found["f1"]) < 1e-9, (found, s)


def test_search_with_the_shipped_classifier(placer, tmp_path):
    """`--search` refines the shipped model's program with its classifier;
    without it (the default) the greedy program is written; a model folder
    without a classifier refuses `--search`; and the searched program
    executes to the mask `suggest` reports."""
    shipped = REPO / "models/default"
    assert (shipped / "classifier/model.bpk").exists()
    names = {}
    for label, extra in [("default", []), ("search", ["--search"])]:
        p = run(placer, "eval", "--json", *extra)
        assert p.returncode == 0, p.stderr
        table = json.loads(p.stdout)
        names[label] = table["predictor"]
        assert {r["category"] for r in table["per_category"]} >= {"bookshelf", "dining_chair", "double_bed"}
        assert sum(r["pairs"] for r in table["per_category"]) == table["rows"][-1]["pairs"]
    assert names == {"default": "model", "search": "model+search"}
    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    bare = tmp_path / "bare"
    shutil.copytree(shipped, bare, ignore=shutil.ignore_patterns("classifier"))
    out = tmp_path / "s.npy"
    p = run(placer, "suggest", str(scene), "--object", "nightstand", "--model", str(bare), "--search", "--out", str(out))
    assert_one_line_error(p, "--search", "classifier")
    assert not out.exists()
    p = run(placer, "suggest", str(scene), "--object", "nightstand", "--search", "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    again = tmp_path / "e.npy"
    e = run(placer, "exec", str(scene), "--object", "nightstand", "--program", json.loads(p.stdout)["program"], "--out", str(again))
    assert e.returncode == 0, e.stderr
    assert (np.load(again) == np.load(out)).all()


@pytest.mark.parametrize("flag", [
    ["--search", "--search-threshold", "1.5"],
    ["--search", "--search-threshold", "nan"],
    ["--search-samples", "4"],
])
def test_bad_search_settings_are_refused(placer, tmp_path, flag):
    scene = REPO / "fixtures/scenes/rect-bedroom.json"
    out = tmp_path / "mask.npy"
    p = run(placer, "suggest", str(scene), "--object", "nightstand", "--out", str(out), *flag)
    assert_one_line_error(p, "--search")
    assert not out.exists()


def check_target_lines(placer, tmp_path, lines, steps):
    """`--programs`: a line per pair and step whose program, executed with
    `exec` and scored by the NumPy metric, gives the line's scores; the
    lines of a step average to its table."""
    import reference_metric as M

    rows = [json.loads(l) for l in lines.read_text().splitlines()]
    pairs_dir = REPO / "data/default/pairs/val"
    n = steps[0]["table"]["rows"][-1]["pairs"]
    assert [r["step"] for r in rows] == [0] * n + [1] * n
    for s in steps:
        mine = [r["scores"]["f1"] for r in rows if r["step"] == s["step"]]
        assert abs(np.mean(mine) - s["table"]["rows"][-1]["f1"]) < 1e-9
    moved = [(a, b) for a, b in zip(rows[:n], rows[n:]) if a["program"] != b["program"]]
    assert len(moved) == steps[1]["changed"] > 0
    for _, row in moved[:4]:
        pair = json.loads((pairs_dir / f"{row['pair']}.json").read_text())
        assert pair["query"]["category"] == row["category"]
        scene = tmp_path / "scene.json"
        scene.write_text(json.dumps(pair["scene"]))
        out = tmp_path / "m.npy"
        e = run(placer, "exec", str(scene), "--object", row["category"], "--size",
                *map(str, pair["query"]["size"]), "--resolution", str(pair["resolution"]),
                "--program", row["program"], "--out", str(out))
        assert e.returncode == 0, e.stderr
        truth = np.load(pairs_dir / pair["mask"]).astype(bool)
        got = M.score_pair(pair, np.load(out).astype(bool), truth)
        assert abs(got.f1 - row["scores"]["f1"]) < 1e-9, (row, got)
    # tools/target_changes.py reads the file: every changed pair counted once.
    t = subprocess.run([sys.executable, str(REPO / "tools/target_changes.py"), str(lines), "--min-pairs", "1"],
                       capture_output=True, text=True, timeout=60)
    assert t.returncode == 0, t.stderr
    changed, by_step = t.stdout.split("changed programs")[1].split("each step's changes")
    kinds = changed.splitlines()[1:]
    assert sum(int(k.split()[-5]) for k in kinds) == steps[1]["changed"], t.stdout
    # ... and each step's changes, with the F1 they lost and gained.
    step_lines = by_step.splitlines()[1:]
    assert [line.split()[1] for line in step_lines] == ["1:"], t.stdout
    assert int(step_lines[0].split()[2]) == steps[1]["changed"], t.stdout
    lost, gained = (float(x) for x in step_lines[0].split()[-3:][::2])
    total = n * (steps[1]["table"]["rows"][-1]["f1"] - steps[0]["table"]["rows"][-1]["f1"])
    assert lost <= 0 <= gained and abs(lost + gained - total) < 0.011, (t.stdout, total)


def test_search_step_starts_from_the_naive_programs_and_searches(placer, tmp_path):
    """`search-step`'s step 0 is the naive programs of the pairs' original
    placements, so its table is `eval --predictor naive`'s, pair for pair;
    a step with the shipped model's generator and classifier changes some
    targets, and the same seed gives the same figures; the step's audit
    scores the classifier on the cells it judged against the pairs' masks
    (the shipped classifier ranks them better than chance); a model
    without a classifier is refused in one line; `--programs` writes each
    pair's target after each step."""
    paper = ["--config", str(REPO / "models/default/config.json")]
    p = run(placer, "search-step", "--steps", "1", "--json", *paper)
    assert p.returncode == 0, p.stderr
    steps = json.loads(p.stdout)
    assert [s["step"] for s in steps] == [0, 1]
    # The shipped run's config: the paper's leaves, no tucking.
    naive = run(placer, "eval", "--predictor", "naive", "--grammar", "paper", "--no-tuck", "--json")
    assert naive.returncode == 0, naive.stderr
    want = json.loads(naive.stdout)
    got = steps[0]["table"]
    for a, b in zip(want["rows"] + want["per_category"], got["rows"] + got["per_category"]):
        assert a.get("room_type", a.get("category")) == b.get("room_type", b.get("category"))
        assert a["pairs"] == b["pairs"]
        assert abs(a["f1"] - b["f1"]) < 1e-9 and abs(a["precision"] - b["precision"]) < 1e-9
    one = steps[1]
    assert one["changed"] > 0 and one["candidates"]["accepted"] > 0
    assert one["table"]["rows"][-1]["f1"] != got["rows"][-1]["f1"]
    assert "classifier" not in steps[0]
    audit = one["classifier"]
    assert audit["cells"] > 0 and 0 < audit["inside"] < 1
    assert audit["candidates"] > 0 and audit["cells"] >= audit["candidates"]
    assert sum(v[0] for v in audit["by_category"].values()) == audit["cells"]
    assert set(audit["by_category"]) <= {r["category"] for r in got["per_category"]}
    assert 0.5 < audit["cell_auc"] <= 1 and 0.5 < audit["candidate_auc"] <= 1
    lines = tmp_path / "targets.jsonl"
    again = run(placer, "search-step", "--steps", "1", "--json", *paper, "--programs", str(lines))
    assert json.loads(again.stdout) == steps
    check_target_lines(placer, tmp_path, lines, steps)
    bare = tmp_path / "bare"
    shutil.copytree(REPO / "models/default", bare, ignore=shutil.ignore_patterns("classifier"))
    p = run(placer, "search-step", "--model", str(bare))
    assert_one_line_error(p, "classifier")


def test_judges_of_one_classifier_judge_as_it_does(placer, tmp_path):
    """A model folder's `judges/N/` are averaged with its `classifier/`: a
    copy of that classifier as a further judge (the mean of two equal
    probabilities is exactly either) leaves every search figure as it was,
    and the text output names how many judge; a further judge in a folder
    without `classifier/` is refused in one line."""
    paper = ["--config", str(REPO / "models/default/config.json")]
    judged = tmp_path / "judged"
    shutil.copytree(REPO / "models/default", judged)
    alone = run(placer, "search-step", "--model", str(judged), "--steps", "1", "--json", *paper)
    assert alone.returncode == 0, alone.stderr
    shutil.copytree(judged / "classifier", judged / "judges" / "1")
    two = run(placer, "search-step", "--model", str(judged), "--steps", "1", "--json", *paper)
    assert two.returncode == 0, two.stderr
    a, b = json.loads(alone.stdout), json.loads(two.stdout)
    assert [s["table"] for s in a] == [s["table"] for s in b] and a[1]["changed"] > 0
    text = run(placer, "search-step", "--model", str(judged), "--steps", "0", *paper)
    assert "judged by the mean of 2 classifiers" in text.stdout, text.stdout
    shutil.rmtree(judged / "classifier")
    p = run(placer, "search-step", "--model", str(judged), "--steps", "0")
    assert_one_line_error(p, "judges/1", "classifier/")


def test_search_step_joins_the_targets_with_the_templates_where_they_hold(placer, tmp_path):
    """`search-step --join-templates` also scores the targets joined with
    the model's templates.json, as its answers are: a category without
    templates scores the same both ways, one with them differently, and
    every joined target still holds its pair's piece; a model without
    templates.json is refused in one line."""
    paper = ["--config", str(REPO / "models/default/config.json")]
    p = run(placer, "search-step", "--steps", "0", "--join-templates", "--json", *paper)
    assert p.returncode == 0, p.stderr
    (step,) = json.loads(p.stdout)
    raw = {r["category"]: r for r in step["table"]["per_category"]}
    joined = {r["category"]: r for r in step["joined"]["per_category"]}
    assert raw.keys() == joined.keys()
    templates = json.loads((REPO / "models/default/templates.json").read_text())["categories"]
    assert any(c not in templates for c in raw) and any(c in templates for c in raw)
    for c in raw:
        assert joined[c]["hit"] == 1.0, c
        if c not in templates:
            assert joined[c]["f1"] == raw[c]["f1"], c
    assert any(joined[c]["f1"] != raw[c]["f1"] for c in raw if c in templates)
    plain = run(placer, "search-step", "--steps", "0", "--json", *paper)
    assert "joined" not in json.loads(plain.stdout)[0]
    bare = tmp_path / "bare"
    shutil.copytree(REPO / "models/default", bare, ignore=shutil.ignore_patterns("templates.json"))
    p = run(placer, "search-step", "--model", str(bare), "--steps", "0", "--join-templates")
    assert_one_line_error(p, "templates.json")


def test_bootstrap_refuses_bad_templates_before_it_writes(placer, tmp_path):
    """`--templates` naming an unknown category, not JSON, or missing: one
    line naming the file, and no run folder; so too a config that holds
    proposals to templates (`search.template_share`) without them."""
    bad = tmp_path / "bad.json"
    out = tmp_path / "run"
    for text, word in [('{"format":"placer-templates/1","categories":{"spaceship":{"join":"instead","templates":[]}}}',
                        "spaceship"), ("{", "bad.json")]:
        bad.write_text(text)
        p = run(placer, "bootstrap", "--iters", "0", "--epochs", "1", "--out", out, "--templates", bad)
        assert_one_line_error(p, "--templates", word)
        assert not out.exists()
    p = run(placer, "bootstrap", "--iters", "0", "--out", out, "--templates", tmp_path / "missing.json")
    assert_one_line_error(p, "missing.json")
    assert not out.exists()
    held = json.loads((REPO / "models/default/config.json").read_text())
    held["search"]["template_share"] = 0.8
    (tmp_path / "held.json").write_text(json.dumps(held))
    p = run(placer, "bootstrap", "--iters", "0", "--out", out, "--config", tmp_path / "held.json")
    assert_one_line_error(p, "template_share", "--templates")
    assert not out.exists()


def test_a_band_substitution_is_refused_where_the_grammar_cannot_write_near(placer, tmp_path):
    """`search.substitute.bands` proposes `near(wall)` for a wall's touch: a
    config asking for it with the paper's leaves is refused in one line by
    `bootstrap` (before it writes) and by `search-step` with the shipped
    (paper) model, whichever grammar the config names."""
    config = json.loads((REPO / "models/default/config.json").read_text())
    config["search"]["substitutions"] = 2
    config["search"]["substitute"] = {"walls": True, "objects": True, "sides": True, "bands": True}
    (tmp_path / "bands.json").write_text(json.dumps(config))
    out = tmp_path / "run"
    p = run(placer, "bootstrap", "--iters", "0", "--out", out, "--config", tmp_path / "bands.json")
    assert_one_line_error(p, "search.substitute.bands", "paper")
    assert not out.exists()
    config["generator"]["grammar"] = json.loads(run(placer, "grammar", "--grammar", "v2").stdout)
    (tmp_path / "bands-v2.json").write_text(json.dumps(config))
    p = run(placer, "bootstrap", "--iters", "0", "--out", out, "--config", tmp_path / "bands-v2.json",
            "--grammar", "paper")
    assert_one_line_error(p, "search.substitute.bands", "paper")
    assert not out.exists()
    p = run(placer, "search-step", "--steps", "1", "--config", tmp_path / "bands-v2.json")
    assert_one_line_error(p, "search.substitute.bands", "paper")


def test_ensemble_eval_of_a_model_with_itself_is_the_model(placer, tmp_path):
    """tools/ensemble_eval.py: the shipped model voting with itself scores
    what it scores alone, under every vote, and that is `eval`'s F1."""
    shipped = str(REPO / "models/default")
    p = subprocess.run([sys.executable, str(REPO / "tools/ensemble_eval.py"), "--pairs", str(REPO / "data/default/pairs/val"),
                        "--models", f"{shipped},{shipped}", "--cache", str(tmp_path), "--placer", str(placer)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    alone = float(lines[1].split()[-1])
    votes = [l for l in lines if ">=" in l]
    assert len(votes) == 2
    for v in votes:
        assert float(v.split(":")[1].split()[0]) == alone and "(+0.000," in v, v
    e = run(placer, "eval", "--json")
    assert e.returncode == 0, e.stderr
    assert abs(json.loads(e.stdout)["rows"][-1]["f1"] - alone) < 5e-4


def test_paired_eval_is_the_difference_of_the_two_models_eval(placer, tmp_path):
    """tools/paired_eval.py: its mean paired difference is what `eval`
    says of B minus what it says of A."""
    import shutil
    b = tmp_path / "any-one"
    shutil.copytree(REPO / "models/default", b)
    (b / "vote.json").write_text(json.dumps({"format": "placer-vote/1", "need": 1}))
    pairs = str(REPO / "data/default/pairs/val")
    p = subprocess.run([sys.executable, str(REPO / "tools/paired_eval.py"), "--pairs", pairs,
                        "--a", str(REPO / "models/default"), "--b", str(b), "--placer", str(placer)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    diff = float(p.stdout.split("B - A ")[1].split()[0])
    f1 = {}
    for m in (REPO / "models/default", b):
        e = run(placer, "eval", "--pairs", pairs, "--model", str(m), "--json")
        assert e.returncode == 0, e.stderr
        f1[m] = json.loads(e.stdout)["rows"][-1]["f1"]
    assert diff != 0 and abs(diff - (f1[b] - f1[REPO / "models/default"])) < 5e-4, (diff, f1)


def test_wall_rules_any_orientation_holds_what_back_to_the_wall_holds(placer):
    """tools/wall_rules.py: the rule without `align` sets every cell the
    rule with it sets, so its recall is never lower."""
    p = subprocess.run([sys.executable, str(REPO / "tools/wall_rules.py"), "--pairs", str(REPO / "data/default/pairs/val"),
                        "--categories", "desk,bookshelf", "--placer", str(placer)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    recall = {}
    for line in p.stdout.splitlines():
        cat, rule = line.split()[0], "any" if "any orientation" in line else "back"
        recall[(cat, rule)] = float(line.split("R ")[1])
    assert {c for c, _ in recall} == {"desk", "bookshelf"}, p.stdout
    for cat in ("desk", "bookshelf"):
        assert recall[(cat, "any")] >= recall[(cat, "back")], p.stdout


def tool_on_room(tmp_path: Path, tool: str, floor: list, objects: list) -> str:
    """What tools/TOOL prints for one bedroom of this floor and these pieces."""
    room = {"format": "placer-scene/1", "id": "r", "room_type": "bedroom", "floor": floor, "objects": objects}
    rooms = tmp_path / "rooms.jsonl"
    rooms.write_text(json.dumps(room) + "\n")
    p = subprocess.run([sys.executable, str(REPO / "tools" / tool), str(rooms)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_wall_relations_names_how_each_piece_stands(tmp_path):
    """tools/wall_relations.py on a 4 x 3 m room: a piece with its back
    to the north wall, one with its side to the west wall, one facing the
    east wall, one in the middle, one turned 30 degrees."""
    out = tool_on_room(tmp_path, "wall_relations.py", [[0, 0], [4, 0], [4, 3], [0, 3]], [
        {"category": "nightstand", "size": [0.5, 0.4], "position": [2.0, 2.78], "heading": 180.0},
        {"category": "desk", "size": [1.2, 0.6], "position": [0.62, 1.5], "heading": 0.0},
        {"category": "wardrobe", "size": [1.0, 0.6], "position": [3.68, 1.5], "heading": 90.0},
        {"category": "coffee_table", "size": [1.0, 0.6], "position": [2.0, 1.5], "heading": 0.0},
        {"category": "armchair", "size": [0.8, 0.8], "position": [1.0, 0.6], "heading": 30.0},
    ])
    header, *rows = out.splitlines()
    names = header.split()[2:]
    got = {r.split()[0]: names[[float(v) for v in r.split()[2:]].index(1.0)] for r in rows}
    assert got == {"nightstand": "back", "desk": "side", "wardrobe": "front",
                   "coffee_table": "free", "armchair": "off-axis"}, out


def test_piece_relations_counts_the_pieces_that_stand_with_what_they_belong_to(tmp_path):
    """tools/piece_relations.py: a nightstand against the bed's side keeps
    its relation, one across the room does not; a TV stand facing the bed
    does, one turned away does not."""
    out = tool_on_room(tmp_path, "piece_relations.py", [[0, 0], [5, 0], [5, 4], [0, 4]], [
        {"category": "double_bed", "size": [1.6, 2.0], "position": [2.5, 3.0], "heading": 180},
        {"category": "nightstand", "size": [0.4, 0.4], "position": [1.45, 3.8], "heading": 180},
        {"category": "nightstand", "size": [0.4, 0.4], "position": [4.7, 0.3], "heading": 0},
        {"category": "tv_stand", "size": [1.2, 0.4], "position": [2.5, 0.2], "heading": 0},
        {"category": "tv_stand", "size": [1.2, 0.4], "position": [4.7, 2.0], "heading": 90},
    ])
    lines = {l[:45].strip(): l[45:].strip() for l in out.splitlines()[1:]}
    assert lines["nightstand beside a bed"] == "0.50 of 2", out
    assert lines["TV stand facing a seat"] == "0.50 of 2", out
    assert lines["coffee table in front of a sofa"] == "-", out
