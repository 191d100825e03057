"""Independent NumPy reference of the location-distribution metric
(shared/spec/evaluation.md), written from the spec, not from the Rust code.

Public API:

    disk_offsets(t, r)                          -> int array [n, 2] of (di, dj)
    dilate(mask, t, r)                          -> bool, same shape ([H, W] or [4, H, W])
    prf(counts)                                 -> (precision, recall, f1)
    hit(pred, xc, yc, position, t)              -> bool
    score(pred, truth, xc, yc, position, t, r)  -> Scores
    score_pair(pair, pred, truth, t)            -> Scores (grid from the pair's scene)
    aggregate(room_types, scores)               -> [row dict], sorted room types then "all"
    load_pairs(folder)                          -> [(pair dict, truth bool [4, H, W])]

Conventions (scene-format.md): a mask is [4, H, W], cell [k, i, j] is centred
at (xmin + (j + 0.5) r, ymin + (i + 0.5) r); row 0 is the southmost.

- D(M): every cell whose centre lies within t of the centre of a set cell of M,
  in cells: offsets (di, dj) with di^2 + dj^2 <= (t / r)^2 + 1e-9. Cells off the
  grid do not exist (no wrap-around).
- precision = |P & D(G)| / |P|, recall = |G & D(P)| / |G|, F1 = 2pr / (p + r);
  an empty P scores 0, 0, 0.
- hit: the collapsed prediction has a set cell with
  sqrt(dx*dx + dy*dy) <= t, (dx, dy) = cell centre - original position.
- oriented F1: no collapse, D per orientation slice, the four counts summed over
  the slices, F1 from the sums.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import reference_executor as R

DEFAULT_T = 0.10
FIELDS = ("precision", "recall", "f1", "hit", "oriented_f1")


@dataclass(frozen=True)
class Scores:
    precision: float
    recall: float
    f1: float
    hit: float
    oriented_f1: float

    def as_dict(self):
        return asdict(self)


def disk_offsets(t: float, r: float) -> np.ndarray:
    """Integer offsets (di, dj) with di^2 + dj^2 <= (t / r)^2 + 1e-9."""
    radius = t / r
    lim = radius * radius + 1e-9
    n = int(math.floor(math.sqrt(lim))) + 1  # generous bound; the filter decides
    d = np.arange(-n, n + 1)
    di, dj = np.meshgrid(d, d, indexing="ij")
    keep = (di * di + dj * dj).astype(np.float64) <= lim
    return np.stack([di[keep], dj[keep]], axis=1)


def dilate_offsets(mask: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """out[..., i + di, j + dj] |= mask[..., i, j] for every offset, inside the grid."""
    m = np.asarray(mask, dtype=bool)
    H, W = m.shape[-2], m.shape[-1]
    out = np.zeros_like(m)
    for di, dj in offsets:
        di, dj = int(di), int(dj)
        if abs(di) >= H or abs(dj) >= W:
            continue
        dst_i = slice(max(di, 0), H + min(di, 0))
        src_i = slice(max(-di, 0), H - max(di, 0))
        dst_j = slice(max(dj, 0), W + min(dj, 0))
        src_j = slice(max(-dj, 0), W - max(dj, 0))
        out[..., dst_i, dst_j] |= m[..., src_i, src_j]
    return out


def dilate(mask: np.ndarray, t: float, r: float) -> np.ndarray:
    return dilate_offsets(mask, disk_offsets(t, r))


def counts(p: np.ndarray, g: np.ndarray, offsets: np.ndarray):
    """(|P & D(G)|, |P|, |G & D(P)|, |G|) over every cell of the arrays."""
    p = np.asarray(p, dtype=bool)
    g = np.asarray(g, dtype=bool)
    assert p.shape == g.shape, (p.shape, g.shape)
    return (
        int(np.count_nonzero(p & dilate_offsets(g, offsets))),
        int(np.count_nonzero(p)),
        int(np.count_nonzero(g & dilate_offsets(p, offsets))),
        int(np.count_nonzero(g)),
    )


def prf(c):
    p_and_dg, n_p, g_and_dp, n_g = c
    if n_p == 0:
        return 0.0, 0.0, 0.0
    precision = p_and_dg / n_p
    recall = g_and_dp / n_g if n_g else 0.0  # G is never empty in real pairs
    f1 = 2.0 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return precision, recall, f1


def hit(pred: np.ndarray, xc: np.ndarray, yc: np.ndarray, position, t: float) -> bool:
    """Collapsed prediction has a set cell whose centre is within t (metres)."""
    col = np.asarray(pred, dtype=bool)
    if col.ndim == 3:
        col = col.any(axis=0)
    ii, jj = np.nonzero(col)
    if ii.size == 0:
        return False
    dx = xc[jj] - float(position[0])
    dy = yc[ii] - float(position[1])
    return bool(np.any(np.sqrt(dx * dx + dy * dy) <= t))


def score(pred, truth, xc, yc, position, t: float, r: float) -> Scores:
    pred = np.asarray(pred, dtype=bool)
    truth = np.asarray(truth, dtype=bool)
    assert pred.shape == truth.shape and pred.ndim == 3 and pred.shape[0] == 4, (pred.shape, truth.shape)
    off = disk_offsets(t, r)
    precision, recall, f1 = prf(counts(pred.any(axis=0), truth.any(axis=0), off))
    _, _, of1 = prf(counts(pred, truth, off))  # dilation per slice, counts over all 4 slices
    h = hit(pred, xc, yc, position, t)
    return Scores(precision, recall, f1, 1.0 if h else 0.0, of1)


def pair_grid(pair: dict, categories: dict | None = None):
    sc = R.load_scene(pair["scene"], categories or {})
    return sc, R.make_grid(sc, pair.get("resolution", R.DEFAULT_RESOLUTION))


def score_pair(pair: dict, pred, truth, t: float = DEFAULT_T, grid=None) -> Scores:
    if grid is None:
        _, grid = pair_grid(pair)
    assert truth.shape == (4, grid.H, grid.W), f"{pair['id']}: truth {truth.shape} vs grid {(4, grid.H, grid.W)}"
    return score(pred, truth, grid.xc, grid.yc, pair["original"]["position"], t, grid.r)


def aggregate(room_types, scores):
    """Rows like `placer eval --json`: one per room type (sorted), then "all";
    each figure the plain mean over the row's pairs."""
    by = {}
    for rt, s in zip(room_types, scores):
        by.setdefault(rt, []).append(s)

    def row(name, ss):
        return {"room_type": name, "pairs": len(ss),
                **{f: math.fsum(getattr(s, f) for s in ss) / len(ss) for f in FIELDS}}

    rows = [row(rt, by[rt]) for rt in sorted(by)]
    rows.append(row("all", list(scores)))
    return rows


def load_truth(path) -> np.ndarray:
    m = np.load(path, allow_pickle=False)
    assert m.dtype in (np.uint8, np.bool_) and m.ndim == 3 and m.shape[0] == 4, f"{path}: {m.dtype} {m.shape}"
    return m.astype(bool)


def load_pairs(folder):
    folder = Path(folder)
    out = []
    for f in sorted(folder.glob("*.json")):
        pair = json.loads(f.read_text(encoding="utf-8"))
        out.append((pair, load_truth(folder / pair["mask"])))
    return out
