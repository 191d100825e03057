"""Independent NumPy reference for the placement DSL (docs/dsl.md).

Every float expression below follows docs/dsl.md literally (same operands, same
order, IEEE-754 binary64; NumPy never fuses multiply-adds), so the masks must
be bit-identical to the Rust executor's.

Public API:

    load_categories(path, default_tucks)   -> {name: holds_humans} with .tucks
    load_scene(scene_dict, categories)     -> Scene (floor made CCW, walls, snapped boxes)
    make_grid(scene, resolution=0.05)      -> Grid
    validity(scene, size, grid, t=0.02, category=None, tuck=True) -> bool [4, H, W]
    parse_program(text)                    -> tree   (raises ProgramParseError)
    print_program(tree)                    -> canonical text, e.g. and(attach(wall0,up),face(obj2))
    check_program(tree, scene)             -> None   (raises ProgramCheckError)
    eval_program(tree, scene, size, grid)  -> bool [4, H, W]   (program only, no validity)
    execute(scene, program, size, ...)     -> bool [4, H, W]   (program AND validity)
    random_program(scene, rng, max_depth=4)-> tree

Trees are tuples:
    ("and", a, b) | ("or", a, b)
    ("attach", ref, dir) | ("reachable_by_arm", ref, dir)    dir in DIRS
    ("align", ref) | ("face", ref) | ("centred", ref) | ("near", ref) | ("far", ref)
    ("gap", ref, lo_cm, hi_cm)    hi_cm None for inf
    ref = ("wall", n) | ("obj", n)
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

# The program side (vocabulary, text form, random programs) is its own file;
# it is re-exported here so `reference_executor` stays the one entry point.
from reference_validity import (  # noqa: F401
    DEFAULT_TOLERANCE,
    footprint,
    half_extents,
    load_tucks,
    validity,
)
from reference_program import (  # noqa: F401
    DIR_OFFSET,
    DIRS,
    LEAVES,
    PlacerError,
    ProgramParseError,
    iter_leaves,
    metres_text,
    parse_program,
    print_program,
    program_depth,
    random_leaf,
    random_program,
)

DEFAULT_RESOLUTION = 0.05
ATTACH_A = 0.15
REACH_R0 = 0.15
REACH_R1 = 0.60
MAX_SIDE = 4096
MAX_CELLS = 1 << 26

CENTRED_C = 0.10
NEAR_MIN, NEAR_MAX = 0.15, 1.0


class SceneError(PlacerError):
    pass


class ProgramCheckError(PlacerError):
    pass


# --------------------------------------------------------------------------
# categories


class Categories(dict):
    """{name: holds_humans}, and `tucks`: {(name, under): depth}."""

    tucks: dict = {}


def load_categories(path, default_tucks: dict | None = None) -> Categories:
    """placer-categories/1 file -> Categories; a table that states no
    `tucks_under` takes `default_tucks` for its categories (load_tucks)."""
    with open(path, "r", encoding="utf-8") as f:
        data = json.load(f)
    cats = Categories({c["name"]: bool(c.get("holds_humans", False)) for c in data["categories"]})
    cats.tucks = load_tucks(path, default_tucks)
    return cats


# --------------------------------------------------------------------------
# scene


@dataclass
class RefBox:
    kind: str  # "wall", "door" or "object"
    k: int  # snapped orientation 0..3
    x0: float
    x1: float
    y0: float
    y1: float
    holds_humans: bool
    category: str = ""
    footprint: tuple | None = None  # (cx, cy, cos, sin, w/2, d/2) when off the axes


@dataclass
class Scene:
    id: str
    floor: list  # [(x, y)] CCW, as stored after loading
    objects: list  # RefBox per object of the partial scene (doors included)
    walls: list  # RefBox per wall (edge i: vertex i -> vertex i+1)
    raw: dict = field(default_factory=dict)
    tucks: dict = field(default_factory=dict)  # {(category, under): depth}


def _finite(v, what):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SceneError(f"{what}: expected a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise SceneError(f"{what}: non-finite value {v!r}")
    return v


def snap_k(heading: float) -> int:
    """k = floor(heading / 90 + 0.5) mod 4 (Euclidean)."""
    return int(math.floor(heading / 90.0 + 0.5)) % 4


def snapped_box(cx, cy, w, d, heading):
    k = snap_k(heading)
    ax, ay = half_extents(w, d, k)
    return k, cx - ax, cx + ax, cy - ay, cy + ay


def _orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment(a, b, p):
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def _segments_intersect(p1, p2, p3, p4):
    d1 = _orient(p3, p4, p1)
    d2 = _orient(p3, p4, p2)
    d3 = _orient(p1, p2, p3)
    d4 = _orient(p1, p2, p4)
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
        return True
    if d1 == 0 and _on_segment(p3, p4, p1):
        return True
    if d2 == 0 and _on_segment(p3, p4, p2):
        return True
    if d3 == 0 and _on_segment(p1, p2, p3):
        return True
    if d4 == 0 and _on_segment(p1, p2, p4):
        return True
    return False


def _check_simple(pts):
    n = len(pts)
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        for j in range(i + 1, n):
            c, d = pts[j], pts[(j + 1) % n]
            if j == i + 1 or (i == 0 and j == n - 1):
                # adjacent edges share one vertex; they may not fold back on each other
                shared, other_a, other_b = (b, a, d) if j == i + 1 else (a, b, c)
                if _orient(other_a, shared, other_b) == 0:
                    v1 = (other_a[0] - shared[0], other_a[1] - shared[1])
                    v2 = (other_b[0] - shared[0], other_b[1] - shared[1])
                    if v1[0] * v2[0] + v1[1] * v2[1] > 0:
                        return False
                continue
            if _segments_intersect(a, b, c, d):
                return False
    return True


def holds_humans_of(obj: dict, categories: dict) -> bool:
    cat = obj.get("category", "")
    if cat == "door":
        return False  # docs/dsl.md: doors never hold humans
    if "holds_humans" in obj:
        return bool(obj["holds_humans"])
    return bool(categories.get(cat, False))  # unknown categories hold no humans


def load_scene(d: dict, categories: dict | None = None) -> Scene:
    """placer-scene/1 dict -> Scene. Clockwise floors are reversed to
    [v0, v(n-1), ..., v1]; walls follow the stored CCW order."""
    categories = categories or {}
    if not isinstance(d, dict):
        raise SceneError("scene: expected a JSON object")
    floor = d.get("floor")
    if not isinstance(floor, list) or len(floor) < 3:
        raise SceneError("floor: need at least 3 vertices")
    pts = []
    for i, v in enumerate(floor):
        if not isinstance(v, list) or len(v) != 2:
            raise SceneError(f"floor[{i}]: expected [x, y]")
        pts.append((_finite(v[0], f"floor[{i}][0]"), _finite(v[1], f"floor[{i}][1]")))
    n = len(pts)
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        if a[0] == b[0] and a[1] == b[1]:
            raise SceneError(f"floor: zero-length edge {i}")
    area2 = 0.0
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        area2 += a[0] * b[1] - b[0] * a[1]
    if area2 == 0.0:
        raise SceneError("floor: zero area")
    if not _check_simple(pts):
        raise SceneError("floor: not a simple polygon")
    if area2 < 0.0:
        pts = [pts[0]] + pts[:0:-1]

    walls = []
    for i in range(n):
        (xi, yi), (xj, yj) = pts[i], pts[(i + 1) % n]
        dx = xj - xi
        dy = yj - yi
        nx, ny = -dy, dx
        heading = math.degrees(math.atan2(nx, ny))
        k = snap_k(heading)
        if dx == 0.0 or dy == 0.0:
            # axis-aligned wall: its edge's bounding box
            box = (min(xi, xj), max(xi, xj), min(yi, yj), max(yi, yj))
        else:
            # oblique wall: snapped box of (midpoint, [length, 0], heading)
            cx = (xi + xj) * 0.5
            cy = (yi + yj) * 0.5
            length = float(np.hypot(dx, dy))  # C hypot, as Rust f64::hypot
            _, x0, x1, y0, y1 = snapped_box(cx, cy, length, 0.0, heading)
            box = (x0, x1, y0, y1)
        walls.append(RefBox("wall", k, *box, holds_humans=False, category="wall"))

    objs_raw = d.get("objects", [])
    if not isinstance(objs_raw, list):
        raise SceneError("objects: expected a list")
    objects = []
    for i, o in enumerate(objs_raw):
        if not isinstance(o, dict):
            raise SceneError(f"objects[{i}]: expected an object")
        cat = o.get("category")
        if not isinstance(cat, str):
            raise SceneError(f"objects[{i}].category: expected a string")
        try:
            w, dd = o["size"]
            cx, cy = o["position"]
            h = o["heading"]
        except (KeyError, TypeError, ValueError):
            raise SceneError(f"objects[{i}]: needs size [w, d], position [x, y], heading")
        w = _finite(w, f"objects[{i}].size[0]")
        dd = _finite(dd, f"objects[{i}].size[1]")
        cx = _finite(cx, f"objects[{i}].position[0]")
        cy = _finite(cy, f"objects[{i}].position[1]")
        h = _finite(h, f"objects[{i}].heading")
        if not (w > 0 and dd > 0):
            raise SceneError(f"objects[{i}].size: sizes must be positive, got {[w, dd]}")
        k, x0, x1, y0, y1 = snapped_box(cx, cy, w, dd, h)
        kind = "door" if cat == "door" else "object"
        objects.append(RefBox(kind, k, x0, x1, y0, y1, holds_humans_of(o, categories), cat,
                              footprint(cx, cy, w, dd, h)))
    return Scene(str(d.get("id", "")), pts, objects, walls, d, dict(getattr(categories, "tucks", {})))


# --------------------------------------------------------------------------
# grid


@dataclass
class Grid:
    xmin: float
    ymin: float
    r: float
    W: int
    H: int
    xc: np.ndarray  # [W]
    yc: np.ndarray  # [H]


def make_grid(scene: Scene, resolution: float = DEFAULT_RESOLUTION) -> Grid:
    r = float(resolution)
    if not (math.isfinite(r) and r > 0):
        raise PlacerError(f"resolution: must be positive, got {resolution!r}")
    xs = [p[0] for p in scene.floor]
    ys = [p[1] for p in scene.floor]
    xmin, xmax, ymin, ymax = min(xs), max(xs), min(ys), max(ys)
    W = math.ceil((xmax - xmin) / r - 1e-9)
    H = math.ceil((ymax - ymin) / r - 1e-9)
    if W > MAX_SIDE or H > MAX_SIDE or 4 * H * W > MAX_CELLS:
        raise PlacerError(f"grid {H}x{W} too large")
    xc = xmin + (np.arange(W, dtype=np.float64) + 0.5) * r
    yc = ymin + (np.arange(H, dtype=np.float64) + 0.5) * r
    return Grid(xmin, ymin, r, W, H, xc, yc)


def _box_mask(grid: Grid, xlo, xhi, ylo, yhi) -> np.ndarray:
    """Closed box in cell-centre coordinates -> [H, W] bool."""
    mx = (xlo <= grid.xc) & (grid.xc <= xhi)
    my = (ylo <= grid.yc) & (grid.yc <= yhi)
    return my[:, None] & mx[None, :]


# --------------------------------------------------------------------------
# programs against a scene (validity: reference_validity.py)


def resolve_ref(scene: Scene, ref) -> RefBox:
    kind, n = ref
    pool = scene.walls if kind == "wall" else scene.objects
    if n < 0 or n >= len(pool):
        raise ProgramCheckError(f"{kind}{n}: no such {'wall' if kind == 'wall' else 'object'} (scene has {len(pool)})")
    return pool[n]


def check_program(tree, scene: Scene):
    for leaf in iter_leaves(tree):
        b = resolve_ref(scene, leaf[1])
        if leaf[0] == "reachable_by_arm" and not b.holds_humans:
            raise ProgramCheckError(f"reachable_by_arm({leaf[1][0]}{leaf[1][1]}): reference does not hold humans")


# --------------------------------------------------------------------------
# leaves


def _side(b: RefBox, D: int):
    """(s, l0, l1) of the named side D."""
    if D == 0:
        return b.y1, b.x0, b.x1
    if D == 1:
        return b.x1, b.y0, b.y1
    if D == 2:
        return b.y0, b.x0, b.x1
    return b.x0, b.y0, b.y1


def _band_leaf(grid: Grid, b: RefBox, D: int, size, gaps) -> np.ndarray:
    w, d = float(size[0]), float(size[1])
    s, l0, l1 = _side(b, D)
    out = np.zeros((4, grid.H, grid.W), dtype=bool)
    for k in range(4):
        qx, qy = half_extents(w, d, k)
        e = qy if D in (0, 2) else qx
        g0, g1 = gaps(e)
        if D in (0, 1):
            base = s + e
            lo = base + g0
            hi = base + g1
        else:
            base = s - e
            lo = base - g1
            hi = base - g0
        if D in (0, 2):
            out[k] = _box_mask(grid, l0, l1, lo, hi)
        else:
            out[k] = _box_mask(grid, lo, hi, l0, l1)
    return out


def _face_leaf(grid: Grid, b: RefBox) -> np.ndarray:
    inf = math.inf
    out = np.zeros((4, grid.H, grid.W), dtype=bool)
    for k in range(4):
        D = (k + 2) % 4
        s, l0, l1 = _side(b, D)
        lo, hi = (s, inf) if D in (0, 1) else (-inf, s)
        if D in (0, 2):
            out[k] = _box_mask(grid, l0, l1, lo, hi)
        else:
            out[k] = _box_mask(grid, lo, hi, l0, l1)
    return out


def _gap_leaf(grid: Grid, b: RefBox, size, lo: float, hi: float) -> np.ndarray:
    """near / far / gap: the L-infinity gap between the query's footprint
    and the reference's box in (lo, hi]; a strict bound is the closed bound
    at the next float, and an infinite hi grows the outer box to the plane."""
    w, d = float(size[0]), float(size[1])
    inf = math.inf
    up = lambda v: math.nextafter(v, inf)  # noqa: E731
    down = lambda v: math.nextafter(v, -inf)  # noqa: E731
    out = np.zeros((4, grid.H, grid.W), dtype=bool)
    for k in range(4):
        qx, qy = half_extents(w, d, k)

        def grown(g):
            return (b.x0 - qx) - g, (b.x1 + qx) + g, (b.y0 - qy) - g, (b.y1 + qy) + g

        ox0, ox1, oy0, oy1 = grown(hi)
        ix0, ix1, iy0, iy1 = grown(lo)
        if ix0 > ix1 or iy0 > iy1:  # a negative lo shrank the inner box to nothing
            out[k] |= _box_mask(grid, ox0, ox1, oy0, oy1)
            continue
        boxes = [(ox0, ox1, up(iy1), oy1), (ox0, ox1, oy0, down(iy0)),
                 (ox0, down(ix0), iy0, iy1), (up(ix1), ox1, iy0, iy1)]
        for box in boxes:
            out[k] |= _box_mask(grid, *box)
    return out


def eval_program(tree, scene: Scene, size, grid: Grid) -> np.ndarray:
    op = tree[0]
    if op == "and":
        return eval_program(tree[1], scene, size, grid) & eval_program(tree[2], scene, size, grid)
    if op == "or":
        return eval_program(tree[1], scene, size, grid) | eval_program(tree[2], scene, size, grid)
    b = resolve_ref(scene, tree[1])
    if op == "attach":
        D = (b.k + DIR_OFFSET[tree[2]]) % 4
        return _band_leaf(grid, b, D, size, lambda e: (-(0.15 * e), ATTACH_A))
    if op == "reachable_by_arm":
        if not b.holds_humans:
            raise ProgramCheckError("reachable_by_arm: reference does not hold humans")
        D = (b.k + DIR_OFFSET[tree[2]]) % 4
        return _band_leaf(grid, b, D, size, lambda e: (REACH_R0, REACH_R1))
    if op == "align":
        out = np.zeros((4, grid.H, grid.W), dtype=bool)
        out[b.k] = True
        return out
    if op == "face":
        return _face_leaf(grid, b)
    if op == "centred":
        inf = math.inf
        cx, cy = (b.x0 + b.x1) * 0.5, (b.y0 + b.y1) * 0.5
        band = (_box_mask(grid, cx - CENTRED_C, cx + CENTRED_C, -inf, inf) if b.k % 2 == 0
                else _box_mask(grid, -inf, inf, cy - CENTRED_C, cy + CENTRED_C))
        return np.broadcast_to(band, (4, grid.H, grid.W)).copy()
    if op == "near":
        return _gap_leaf(grid, b, size, NEAR_MIN, NEAR_MAX)
    if op == "far":
        return _gap_leaf(grid, b, size, NEAR_MAX, math.inf)
    if op == "gap":
        return _gap_leaf(grid, b, size, tree[2] / 100, math.inf if tree[3] is None else tree[3] / 100)
    raise ValueError(f"bad node {op!r}")


# --------------------------------------------------------------------------
# whole execution


def check_size(size):
    if len(size) != 2:
        raise PlacerError("size: expected [w, d]")
    w, d = float(size[0]), float(size[1])
    if not (math.isfinite(w) and math.isfinite(d) and w > 0 and d > 0):
        raise PlacerError(f"size: must be positive and finite, got {list(size)!r}")
    return (w, d)


def execute(scene, program, size, categories: dict | None = None, resolution: float = DEFAULT_RESOLUTION,
            t: float = DEFAULT_TOLERANCE, category: str | None = None, valid: np.ndarray | None = None,
            tuck: bool = True):
    """Program AND validity -> bool [4, H, W]. `scene` is a dict or Scene,
    `program` text or tree, `category` the query's (for tucking). `valid`
    may pass a cached validity mask."""
    categories = categories or {}
    if category is not None and categories and category not in categories:
        raise PlacerError(f"--object: unknown category {category!r}")
    size = check_size(size)
    sc = scene if isinstance(scene, Scene) else load_scene(scene, categories)
    tree = parse_program(program) if isinstance(program, str) else program
    check_program(tree, sc)
    grid = make_grid(sc, resolution)
    if valid is None:
        valid = validity(sc, size, grid, t, category, tuck)
    return eval_program(tree, sc, size, grid) & valid
