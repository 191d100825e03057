"""Band facts: programs of `gap` leaves (docs/dsl.md) that say how far a
training piece stands from the walls, for `tools/templates.py` to count
like naive programs and to fit each template's bands on the pieces that
hold it.

The naive programs say `attach` against a wall and, from v2 on, `near` or
`far` of it; the split at 1.0 m cuts through the bands world-v1 places
pieces in (a sofa with its back 0.8-1.2 m off a wall, a dining table at
least 0.7 m clear of every wall). A piece that touches no wall (every gap
over `attach`'s 0.15 m) has two facts, each written as its own gap, give
or take half a grid cell; one against a wall has none, since that wall
places it and a gap to another is happenstance:

- `behind`: the nearest wall the piece turns its back to (it faces the way
  the wall does: `align`, and stands straight across from it), at most
  `BEHIND_MAX` off: `and(gap(wallW,g-,g+),align(wallW))`;
- `clear`: its gap to each wall: `and(gap(wall0,g0,inf),...)`.

`fit` turns the gaps of a template's holders into one band: the
`quantile`-th lowest of their lower bounds and the `quantile`-th highest of
their upper bounds (per piece, the lowest and highest of its leaves).
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np

import reference_executor as R

ATTACH = R.ATTACH_A  # a gap this small is attach's
BEHIND_MAX = 2.0  # further than this a piece stands free of the wall
HALF_CELL = 0.025  # half the default 0.05 m grid
GAP = re.compile(r"gap\(([^,()]+),(\d+\.\d\d),(\d+\.\d\d|inf)\)")


def gap(a: R.RefBox, b: R.RefBox) -> float:
    """The L-infinity gap between two boxes (negative when they overlap)."""
    return max(b.x0 - a.x1, a.x0 - b.x1, b.y0 - a.y1, a.y0 - b.y1)


def across(a: R.RefBox, wall: R.RefBox) -> bool:
    """Whether `a` stands straight across from the wall: their spans along
    it overlap, so the gap is measured along the wall's normal."""
    if wall.k % 2 == 0:  # a wall facing north or south runs east-west
        return min(a.x1, wall.x1) > max(a.x0, wall.x0)
    return min(a.y1, wall.y1) > max(a.y0, wall.y0)


def point(ref: str, g: float, open_above: bool) -> str:
    """A `gap` leaf holding gap `g` and half a cell either side of it, so
    that the cell nearest the piece is in it."""
    lo, hi = math.floor((g - HALF_CELL) * 100), math.ceil((g + HALF_CELL) * 100)
    return f"gap({ref},{R.metres_text(max(lo, 0))},{R.metres_text(None if open_above else hi)})"


def facts(scene: R.Scene, i: int) -> list[str]:
    """The band facts of object `i` of a full training scene: none for a
    piece against a wall (that wall places it; `attach` says so)."""
    piece = scene.objects[i]
    gaps = [gap(piece, w) for w in scene.walls]
    if min(gaps) <= ATTACH:
        return []
    out = []
    behind = [(g, w) for w, (g, wall) in enumerate(zip(gaps, scene.walls))
              if wall.k == piece.k and g <= BEHIND_MAX and across(piece, wall)]
    if behind:
        g, w = min(behind)
        out.append(f"and({point(f'wall{w}', g, False)},align(wall{w}))")
    leaves = [point(f"wall{w}", g, True) for w, g in enumerate(gaps)]
    out.append(functools.reduce(lambda a, b: f"and({a},{b})", leaves))
    return out


def generalised(program: str) -> tuple[str, tuple[int, int | None] | None]:
    """The program with each band's numbers as `~` (an open end stays
    `inf`), and the lowest lower bound and highest upper bound of its bands
    in centimetres (`None` when it has no band)."""
    bands = [(round(float(lo) * 100), None if hi == "inf" else round(float(hi) * 100))
             for _, lo, hi in GAP.findall(program)]
    text = GAP.sub(lambda m: f"gap({m.group(1)},~,{'inf' if m.group(3) == 'inf' else '~'})", program)
    if not bands:
        return text, None
    his = [h for _, h in bands]
    return text, (min(lo for lo, _ in bands), None if None in his else max(his))


def fit(text: str, held: list[tuple[int, int | None]], quantile: float) -> str:
    """The template with its `~` filled: one band from its holders' bounds."""
    if "~" not in text:
        return text
    lo = int(np.quantile([b[0] for b in held], quantile, method="lower"))
    his = [b[1] for b in held if b[1] is not None]
    hi = int(np.quantile(his, 1 - quantile, method="higher")) if his else None
    if hi is not None and hi <= lo:
        hi = lo + 1
    lo, hi = R.metres_text(lo), R.metres_text(hi)
    return text.replace("~,inf", f"{lo},inf").replace("~,~", f"{lo},{hi}")
