"""Validity of docs/dsl.md in NumPy, for the independent reference: the
query's footprint inside the floor, clear of every object (a rotated one by
its true footprint), except where one tucks under the other.

Written from docs/dsl.md alone, with the document's float expressions in
its order, so the masks are bit-identical to the Rust executor's.
"""

from __future__ import annotations

import json
import math

import numpy as np

DEFAULT_TOLERANCE = 0.02


def half_extents(w: float, d: float, k: int):
    """(ax, ay) = (w/2, d/2) for k even, else (d/2, w/2); w/2 is w * 0.5."""
    if k % 2 == 0:
        return (w * 0.5, d * 0.5)
    return (d * 0.5, w * 0.5)


def footprint(cx, cy, w, d, heading):
    """(cx, cy, cos, sin, w/2, d/2) of an object off the axes, else None."""
    if math.fmod(heading, 90.0) == 0.0:
        return None
    a = heading * (math.pi / 180.0)
    return (cx, cy, math.cos(a), math.sin(a), w * 0.5, d * 0.5)


def footprint_bounds(f):
    cx, cy, c, s, hw, hd = f
    ex = hw * abs(c) + hd * abs(s)
    ey = hw * abs(s) + hd * abs(c)
    return cx - ex, cx + ex, cy - ey, cy + ey


def load_tucks(path, defaults=None) -> dict:
    """{(category, under): depth} of a placer-categories/1 file. A table that
    states `tucks_under` for no category takes, for each of its categories,
    the relation of `defaults` (a dict like this one's result)."""
    with open(path, "r", encoding="utf-8") as f:
        cats = json.load(f)["categories"]
    if any("tucks_under" in c for c in cats):
        return {(c["name"], u): float(dep) for c in cats for u, dep in c.get("tucks_under", {}).items()}
    names = {c["name"] for c in cats}
    return {(q, u): dep for (q, u), dep in (defaults or {}).items() if q in names}


def _floor_inside(floor, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Crossing test for the points (px[j], py[i]) -> [H, W] bool.
    Edges are those of the stored CCW floor: vertex i -> vertex i+1."""
    n = len(floor)
    inside = np.zeros((py.shape[0], px.shape[0]), dtype=bool)
    for e in range(n):
        xi, yi = floor[e]
        xj, yj = floor[(e + 1) % n]
        cond = (yi > py) != (yj > py)  # [H]
        if not cond.any():
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = (xj - xi) * (py - yi) / (yj - yi) + xi  # [H]
        hit = cond[:, None] & (px[None, :] < xint[:, None])
        inside ^= hit
    return inside


def _own_axes(f, xc, yc, qx, qy, t) -> np.ndarray:
    """[H, W]: penetration deeper than t along both of a footprint's axes."""
    cx, cy, c, s, hw, hd = f
    dx = xc - cx
    dy = yc - cy
    ac, as_ = abs(c), abs(s)
    pu = (dx * c)[None, :] - (dy * s)[:, None]
    qu = qx * ac + qy * as_
    pf = (dx * s)[None, :] + (dy * c)[:, None]
    qf = qx * as_ + qy * ac
    on_u = (np.minimum(pu + qu, hw) - np.maximum(pu - qu, -hw)) > t
    on_f = (np.minimum(pf + qf, hd) - np.maximum(pf - qf, -hd)) > t
    return on_u & on_f


def _tucked(u, v, f, depth):
    """The one that tucks (box u, facing f) against the other (box v); boxes
    are (x0, x1, y0, y1) of scalars or arrays."""
    ux0, ux1, uy0, uy1 = u
    vx0, vx1, vy0, vy1 = v
    if f == 0:
        return (uy0 <= vy0) & (uy1 - vy0 <= depth)
    if f == 1:
        return (ux0 <= vx0) & (ux1 - vx0 <= depth)
    if f == 2:
        return (vy1 <= uy1) & (vy1 - uy0 <= depth)
    return (vx1 <= ux1) & (vx1 - ux0 <= depth)


def _tuck_rule(tucks, query, o):
    """('query', depth, None) | ('object', depth, facing) | None."""
    if query is None:
        return None
    if (query, o.category) in tucks:
        return ("query", tucks[(query, o.category)], None)
    if (o.category, query) in tucks:
        return ("object", tucks[(o.category, query)], o.k)
    return None


def validity(scene, size, grid, t: float = DEFAULT_TOLERANCE, category=None, tuck: bool = True) -> np.ndarray:
    """bool [4, H, W]. `category` is the query's: with `tuck`, the scene's
    `tucks` relation (from its category table) applies to it."""
    w, d = float(size[0]), float(size[1])
    out = np.zeros((4, grid.H, grid.W), dtype=bool)
    xc, yc = grid.xc, grid.yc
    tucks = getattr(scene, "tucks", {}) if tuck else {}
    rules = [_tuck_rule(tucks, category, o) for o in scene.objects]
    for k in range(4):
        if k >= 2 and not any(rules):
            out[k] = out[k - 2]
            continue
        qx, qy = half_extents(w, d, k)
        hx = qx - t
        hy = qy - t
        xl = xc - hx
        xr = xc + hx
        yb = yc - hy
        yt = yc + hy
        ok = _floor_inside(scene.floor, xl, yb)
        ok &= _floor_inside(scene.floor, xr, yb)
        ok &= _floor_inside(scene.floor, xl, yt)
        ok &= _floor_inside(scene.floor, xr, yt)
        for vx, vy in scene.floor:
            inx = (xl < vx) & (vx < xr)
            iny = (yb < vy) & (vy < yt)
            ok &= ~(iny[:, None] & inx[None, :])
        for o, rule in zip(scene.objects, rules):
            f = o.footprint
            x0, x1, y0, y1 = footprint_bounds(f) if f is not None else (o.x0, o.x1, o.y0, o.y1)
            cx_ = (np.minimum(xc + qx, x1) - np.maximum(xc - qx, x0)) > t
            cy_ = (np.minimum(yc + qy, y1) - np.maximum(yc - qy, y0)) > t
            hit = cy_[:, None] & cx_[None, :]
            if f is not None:
                hit &= _own_axes(f, xc, yc, qx, qy, t)
            if rule is not None:
                kind, depth, facing = rule
                q = (xc[None, :] - qx, xc[None, :] + qx, yc[:, None] - qy, yc[:, None] + qy)
                b = (x0, x1, y0, y1)
                waived = _tucked(q, b, k, depth) if kind == "query" else _tucked(b, q, facing, depth)
                hit &= ~np.broadcast_to(waived, hit.shape)
            ok &= ~hit
        out[k] = ok
    return out
