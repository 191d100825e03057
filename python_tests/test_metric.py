"""`placer eval` (the location-distribution metric of shared/spec/evaluation.md)
against the NumPy reference in reference_metric.py.

- Unit tests of the reference on tiny hand-made masks with answers worked out
  by hand, and its dilation against the definition cell by cell.
- `--predictor free`: its prediction is the validity mask, which the reference
  executor reproduces bit for bit (test_executor.py), so every figure of every
  row of the Rust table is recomputed here and must agree to 1e-9; on the val
  pairs (PLACER_VAL_PAIRS / shared world-v1) and on data/default/pairs/val, at
  the default tolerance and at a few others.
- The embedded default (`placer eval` without --pairs) equals
  `--pairs data/default/pairs/val`.
- `--predictor naive`: its masks exist only inside Rust, so only sanity.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import reference_executor as R
import reference_metric as M
from _paths import REPO, val_pairs_dir
from conftest import run_placer

TOL = 1e-9
DEFAULT_PAIRS = REPO / "data" / "default" / "pairs" / "val"


# --------------------------------------------------------------------------
# unit tests of the reference


def _square(H, W, i0, j0, n=5, k=0, slices=None):
    m = np.zeros((4, H, W), dtype=bool)
    for kk in (slices if slices is not None else (k,)):
        m[kk, i0:i0 + n, j0:j0 + n] = True
    return m


def _grid_xy(H, W, r=0.05, xmin=0.0, ymin=0.0):
    return xmin + (np.arange(W) + 0.5) * r, ymin + (np.arange(H) + 0.5) * r


def _score(pred, truth, position=(0.375, 0.375), t=0.10, r=0.05):
    H, W = truth.shape[1:]
    xc, yc = _grid_xy(H, W, r)
    return M.score(pred, truth, xc, yc, position, t, r)


def test_disk_sizes():
    # radius 0, 1, 2 cells; 1.4 excludes the diagonal (2 > 1.96), 1.5 includes it (2 <= 2.25)
    assert len(M.disk_offsets(0.0, 0.05)) == 1
    assert len(M.disk_offsets(0.05, 0.05)) == 5
    assert len(M.disk_offsets(0.07, 0.05)) == 5
    assert len(M.disk_offsets(0.075, 0.05)) == 9
    assert len(M.disk_offsets(0.10, 0.05)) == 13
    # 0.15 / 0.05 = 2.9999999999999996: the 1e-9 slack keeps the radius-3 disk (29 offsets)
    assert len(M.disk_offsets(0.15, 0.05)) == 29
    assert len(M.disk_offsets(0.30, 0.05)) == len(M.disk_offsets(0.6, 0.1))
    off = {tuple(map(int, o)) for o in M.disk_offsets(0.10, 0.05)}
    assert (2, 0) in off and (0, -2) in off and (1, 1) in off and (2, 1) not in off


def test_dilate_matches_definition():
    """Shifted ORs vs the definition (cell centres within t), non-square grid, edges."""
    rng = np.random.default_rng(7)
    r = 0.05
    for t in (0.0, 0.05, 0.07, 0.10, 0.15, 0.23):
        m = rng.random((4, 9, 13)) < 0.08
        m[0, 0, 0] = m[1, 8, 12] = m[2, 0, 12] = True  # corners
        got = M.dilate(m, t, r)
        H, W = m.shape[1:]
        ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
        want = np.zeros_like(m)
        for k in range(4):
            for a, b in zip(*np.nonzero(m[k])):
                d2 = ((ii - a) ** 2 + (jj - b) ** 2).astype(float)
                want[k] |= d2 <= (t / r) ** 2 + 1e-9
        assert np.array_equal(got, want), f"t={t}"
        assert np.array_equal(M.dilate(m[0], t, r), want[0])


def test_identical_masks():
    g = _square(20, 20, 5, 5)
    s = _score(g, g)
    assert s == M.Scores(1.0, 1.0, 1.0, 1.0, 1.0)


def test_shift_two_cells_is_forgiven():
    g = _square(20, 20, 5, 5)
    for di, dj in ((0, 2), (2, 0), (0, -2), (-2, 0), (1, 1), (-1, 1)):
        p = _square(20, 20, 5 + di, 5 + dj)
        s = _score(p, g)
        assert (s.precision, s.recall, s.f1, s.oriented_f1) == (1.0, 1.0, 1.0, 1.0), (di, dj, s)


def test_shift_three_cells_along_one_axis():
    # P columns 8..12, D(G) reaches columns 3..11 on G's rows: column 12 (5 of 25) is out
    g = _square(20, 20, 5, 5)
    for di, dj in ((0, 3), (3, 0), (0, -3), (-3, 0)):
        s = _score(_square(20, 20, 5 + di, 5 + dj), g)
        assert math.isclose(s.precision, 0.8, abs_tol=1e-15), (di, dj, s)
        assert math.isclose(s.recall, 0.8, abs_tol=1e-15), (di, dj, s)
        assert math.isclose(s.f1, 0.8, abs_tol=1e-15)
        assert math.isclose(s.oriented_f1, 0.8, abs_tol=1e-15)


def test_shift_knight_move():
    # shift (2, 1): only P's far corner (11, 10) is 2^2 + 1^2 = 5 > 4 from every G cell,
    # and only G's corner (5, 5) from every P cell -> 24/25 both ways
    g = _square(20, 20, 5, 5)
    s = _score(_square(20, 20, 7, 6), g)
    assert math.isclose(s.precision, 24 / 25, abs_tol=1e-15)
    assert math.isclose(s.recall, 24 / 25, abs_tol=1e-15)
    assert math.isclose(s.f1, 24 / 25, abs_tol=1e-15)


def test_different_sizes():
    # G 5x5 (rows/cols 5..9), P its centre cell (7, 7): P is in G -> precision 1;
    # D(P) is the 13-cell radius-2 disk, all inside G -> recall 13/25
    g = _square(20, 20, 5, 5)
    p = _square(20, 20, 7, 7, n=1)
    s = _score(p, g)
    assert s.precision == 1.0
    assert math.isclose(s.recall, 13 / 25, abs_tol=1e-15)
    assert math.isclose(s.f1, 2 * (13 / 25) / (1 + 13 / 25), rel_tol=1e-15)
    # and the other way round: P = G, truth = the centre cell -> precision 13/25, recall 1
    s = _score(g, p)
    assert math.isclose(s.precision, 13 / 25, abs_tol=1e-15) and s.recall == 1.0


def test_no_wrap_around():
    g = np.zeros((4, 3, 10), dtype=bool)
    p = np.zeros_like(g)
    g[0, :, 0] = True
    p[0, :, 9] = True  # 9 columns away; np.roll would make it 1
    s = _score(p, g, position=(0.025, 0.075))
    assert (s.precision, s.recall, s.f1, s.oriented_f1) == (0.0, 0.0, 0.0, 0.0)


def test_empty_prediction():
    g = _square(20, 20, 5, 5)
    s = _score(np.zeros_like(g), g)
    assert s == M.Scores(0.0, 0.0, 0.0, 0.0, 0.0)


def test_oriented():
    g = _square(20, 20, 5, 5, k=0)
    # right cells, wrong orientation: collapsed perfect, oriented counts [0, 25, 0, 25]
    s = _score(_square(20, 20, 5, 5, k=1), g)
    assert (s.precision, s.recall, s.f1) == (1.0, 1.0, 1.0)
    assert s.oriented_f1 == 0.0
    # both orientations: oriented counts [25, 50, 25, 25] -> p 0.5, r 1, F1 2/3
    s = _score(_square(20, 20, 5, 5, slices=(0, 1)), g)
    assert (s.precision, s.recall, s.f1) == (1.0, 1.0, 1.0)
    assert math.isclose(s.oriented_f1, 2 / 3, rel_tol=1e-15)
    # truth in slices 0 and 2, prediction in 0 only: counts [25, 25, 25, 50] -> p 1, r 0.5
    g2 = _square(20, 20, 5, 5, slices=(0, 2))
    s = _score(_square(20, 20, 5, 5, k=0), g2)
    assert math.isclose(s.oriented_f1, 2 / 3, rel_tol=1e-15)
    # counts are summed before the ratios: slice 0 perfect (25 cells), slice 1 a lone
    # wrong cell -> [25, 26, 25, 25]: p 25/26, r 1
    p = _square(20, 20, 5, 5, k=0)
    p[1, 15, 15] = True
    s = _score(p, g)
    assert math.isclose(s.oriented_f1, 2 * (25 / 26) / (1 + 25 / 26), rel_tol=1e-15)
    assert math.isclose(s.precision, 25 / 26, rel_tol=1e-15)


def test_hit():
    # position = centre of cell (0, 0); cells at 0.0707 m hit, 0.1414 m and 0.15 m do not
    g = _square(10, 10, 0, 0, n=1)
    pos = (0.025, 0.025)
    for (i, j), want in (((0, 0), 1.0), ((1, 1), 1.0), ((0, 1), 1.0), ((2, 2), 0.0), ((0, 3), 0.0), ((3, 0), 0.0)):
        p = np.zeros_like(g)
        p[2, i, j] = True  # any orientation counts: the collapsed prediction
        assert _score(p, g, position=pos).hit == want, (i, j)
    # position off any cell centre and outside the grid
    p = np.zeros_like(g)
    p[0, 0, 9] = True  # centre (0.475, 0.025)
    assert _score(p, g, position=(0.55, 0.025)).hit == 1.0
    assert _score(p, g, position=(0.60, 0.025)).hit == 0.0
    assert _score(p, g, position=(0.475, -0.06)).hit == 1.0


def test_aggregate():
    a = M.Scores(1.0, 0.5, 2 / 3, 1.0, 0.2)
    b = M.Scores(0.0, 0.0, 0.0, 0.0, 0.0)
    c = M.Scores(0.5, 1.0, 2 / 3, 1.0, 0.4)
    rows = M.aggregate(["zoo", "bed", "zoo"], [a, b, c])
    assert [r["room_type"] for r in rows] == ["bed", "zoo", "all"]
    assert [r["pairs"] for r in rows] == [1, 2, 3]
    assert rows[1]["precision"] == 0.75 and rows[1]["hit"] == 1.0
    # "all" is the mean over pairs, not over types
    assert math.isclose(rows[2]["precision"], 0.5) and math.isclose(rows[2]["hit"], 2 / 3)


# --------------------------------------------------------------------------
# Rust vs reference


def _pair_dirs():
    dirs = []
    v = val_pairs_dir()
    for d in (v, DEFAULT_PAIRS):
        if d is not None and d.is_dir() and d.resolve() not in [x.resolve() for x in dirs]:
            dirs.append(d)
    return dirs


PAIR_DIRS = _pair_dirs()
_CACHE: dict = {}


def _free_data(d, categories):
    """[(room_type, pair, truth, free mask, grid)] for a pair folder, cached."""
    key = str(d.resolve())
    if key not in _CACHE:
        out = []
        for pair, truth in M.load_pairs(d):
            sc, grid = M.pair_grid(pair, categories)
            free = R.validity(sc, R.check_size(pair["query"]["size"]), grid, category=pair["query"]["category"])
            out.append((pair["scene"]["room_type"], pair, truth, free, grid))
        assert out, f"no pairs in {d}"
        _CACHE[key] = out
    return _CACHE[key]


def _reference_table(data, t):
    scores = [M.score_pair(p, free, truth, t, grid) for _, p, truth, free, grid in data]
    return M.aggregate([rt for rt, *_ in data], scores)


def _rust_eval(placer, *args):
    r = run_placer(placer, "eval", *args, "--json")
    assert r.returncode == 0, f"placer eval {' '.join(map(str, args))} exited {r.returncode}: {r.stderr.strip()}"
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one JSON line, got {len(lines)}"
    return json.loads(lines[0])


def _compare(rust, want, where, tol=TOL):
    got_rows = rust["rows"]
    assert [r["room_type"] for r in got_rows] == [r["room_type"] for r in want], where
    assert [r["pairs"] for r in got_rows] == [r["pairs"] for r in want], where
    bad = []
    for g, w in zip(got_rows, want):
        for f in M.FIELDS:
            if not (abs(g[f] - w[f]) <= tol):
                bad.append(f"{g['room_type']}.{f}: rust {g[f]!r} reference {w[f]!r} (diff {g[f] - w[f]:.3e})")
    assert not bad, f"{where}: " + "; ".join(bad)


@pytest.mark.parametrize("d", PAIR_DIRS, ids=lambda d: d.parent.parent.parent.name + "/" + d.name)
def test_free_default_tolerance(placer, categories, d):
    data = _free_data(d, categories)
    rust = _rust_eval(placer, "--pairs", d, "--predictor", "free")
    assert rust["predictor"] == "free"
    assert rust["tolerance"] == 0.10
    _compare(rust, _reference_table(data, 0.10), f"{d} t=0.10 (default)")


@pytest.mark.parametrize("t", [0.0, 0.05, 0.075, 0.15, 0.30])
def test_free_other_tolerances(placer, categories, t):
    d = PAIR_DIRS[-1]  # the small embedded set: data/default/pairs/val
    data = _free_data(d, categories)
    rust = _rust_eval(placer, "--pairs", d, "--predictor", "free", "--tolerance", t)
    assert rust["tolerance"] == t
    _compare(rust, _reference_table(data, t), f"{d} t={t}")


@pytest.mark.parametrize("predictor", ["free", "naive"])
def test_embedded_default_equals_default_folder(placer, predictor):
    assert DEFAULT_PAIRS.is_dir(), f"{DEFAULT_PAIRS} missing"
    a = _rust_eval(placer, "--predictor", predictor)
    b = _rust_eval(placer, "--pairs", DEFAULT_PAIRS, "--predictor", predictor)
    assert a["predictor"] == b["predictor"] == predictor
    assert a["tolerance"] == b["tolerance"]
    _compare(a, b["rows"], "embedded vs data/default/pairs/val", tol=1e-12)


@pytest.mark.parametrize("d", PAIR_DIRS, ids=lambda d: d.parent.parent.parent.name + "/" + d.name)
def test_naive_sanity(placer, categories, d):
    data = _free_data(d, categories)
    rust = _rust_eval(placer, "--pairs", d, "--predictor", "naive")
    assert rust["predictor"] == "naive" and rust["tolerance"] == 0.10
    counts = {}
    for rt, *_ in data:
        counts[rt] = counts.get(rt, 0) + 1
    want = [(rt, counts[rt]) for rt in sorted(counts)] + [("all", len(data))]
    assert [(r["room_type"], r["pairs"]) for r in rust["rows"]] == want
    free = {r["room_type"]: r for r in _reference_table(data, 0.10)}
    for r in rust["rows"]:
        name = r["room_type"]
        # the naive program of the original placement must contain it
        assert r["hit"] == 1.0, f"{name}: hit {r['hit']}"
        assert 0.0 < r["precision"] <= 1.0, f"{name}: precision {r['precision']}"
        for f in ("recall", "f1", "oriented_f1"):
            assert 0.0 <= r[f] <= 1.0, f"{name}: {f} {r[f]}"
        # the naive mask is program AND validity, so it cannot recall more than free does
        assert r["recall"] <= free[name]["recall"] + TOL, f"{name}: recall {r['recall']} > free {free[name]['recall']}"
