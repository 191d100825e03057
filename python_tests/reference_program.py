"""The program side of the NumPy reference (docs/dsl.md, "Programs"): the
leaf vocabulary, the text form (tokenizer, parser, canonical printer) and
seeded random programs for the bulk comparisons. No geometry lives here;
`reference_executor` re-exports everything.
"""

from __future__ import annotations

import random
import re

DIRS = ("up", "right", "down", "left")  # offset o = index: up 0, right 1, down 2, left 3
DIR_OFFSET = {d: i for i, d in enumerate(DIRS)}
LEAVES = ("attach", "reachable_by_arm", "align", "face", "centred", "near", "far", "gap")


class PlacerError(ValueError):
    """Any input the executor refuses (the CLI's exit 2)."""


class ProgramParseError(PlacerError):
    def __init__(self, msg: str, offset: int):
        super().__init__(f"{msg} at byte {offset}")
        self.offset = offset


# --------------------------------------------------------------------------
# program text

_TOKEN = re.compile(r"\s*(?:([a-z_]+[0-9]*)|(-?[0-9]+(?:\.[0-9]*)?)|([(),]))")  # wallN / objN are one token


def _tokenize(text: str):
    toks = []
    b = text.encode("utf-8")
    pos = 0
    s = b.decode("latin-1")  # byte offsets == char offsets
    while True:
        m = re.compile(r"\s*").match(s, pos)
        pos = m.end()
        if pos >= len(s):
            break
        m = _TOKEN.match(s, pos)
        if not m or m.end() == pos:
            raise ProgramParseError(f"unexpected character {s[pos]!r}", pos)
        start = m.start(1) if m.group(1) else (m.start(2) if m.group(2) else m.start(3))
        if m.group(1):
            toks.append(("id", m.group(1), start))
        elif m.group(2):
            toks.append(("num", m.group(2), start))
        else:
            toks.append((m.group(3), m.group(3), start))
        pos = m.end()
    toks.append(("eof", "", len(s)))
    return toks


class _Parser:
    def __init__(self, text):
        self.toks = _tokenize(text)
        self.i = 0

    def peek(self):
        return self.toks[self.i]

    def next(self):
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, kind, what=None):
        t = self.next()
        if t[0] != kind:
            raise ProgramParseError(f"expected {what or kind!r}, found {t[1] or 'end of input'!r}", t[2])
        return t

    def node(self):
        t = self.next()
        if t[0] != "id":
            raise ProgramParseError(f"expected a node, found {t[1] or 'end of input'!r}", t[2])
        name = t[1]
        if name in ("and", "or"):
            self.expect("(", "(")
            a = self.node()
            self.expect(",", ",")
            b = self.node()
            self.expect(")", ")")
            return (name, a, b)
        if name in ("attach", "reachable_by_arm"):
            self.expect("(", "(")
            r = self.ref()
            self.expect(",", ",")
            d = self.expect("id", "direction")
            if d[1] not in DIR_OFFSET:
                raise ProgramParseError(f"unknown direction {d[1]!r}", d[2])
            self.expect(")", ")")
            return (name, r, d[1])
        if name == "gap":
            self.expect("(", "(")
            r = self.ref()
            self.expect(",", ",")
            lo = self.metres()
            if lo is None:
                raise ProgramParseError("gap: the lower bound cannot be inf", self.toks[self.i - 1][2])
            self.expect(",", ",")
            hi = self.metres()
            if hi is not None and hi <= lo:
                raise ProgramParseError("gap: the upper bound must be above the lower", self.toks[self.i - 1][2])
            self.expect(")", ")")
            return (name, r, lo, hi)
        if name in ("align", "face", "centred", "near", "far"):
            self.expect("(", "(")
            r = self.ref()
            if self.peek()[0] == ",":
                self.next()
                n = self.expect("id", "null")
                if n[1] != "null":
                    raise ProgramParseError(f"expected 'null', found {n[1]!r}", n[2])
            self.expect(")", ")")
            return (name, r)
        raise ProgramParseError(f"unknown node {name!r}", t[2])

    def metres(self):
        """A distance as whole centimetres (at most two decimals, -327.67
        to 327.67 m), or None for `inf`."""
        t = self.next()
        if t[0] == "id" and t[1] == "inf":
            return None
        m = re.fullmatch(r"(-?)([0-9]{1,3})(?:\.([0-9]{0,2}))?", t[1]) if t[0] == "num" else None
        cm = int(m.group(2)) * 100 + int((m.group(3) or "").ljust(2, "0")) if m else None
        cm = -cm if m and m.group(1) and cm is not None else cm
        if cm is None or abs(cm) > 32767:
            raise ProgramParseError(f"expected a distance in metres or inf, found {t[1] or 'end of input'!r}", t[2])
        return cm

    def ref(self):
        t = self.expect("id", "reference")
        m = re.fullmatch(r"(wall|obj)([0-9]+)", t[1])
        if not m:
            raise ProgramParseError(f"expected wallN or objN, found {t[1]!r}", t[2])
        return (m.group(1), int(m.group(2)))


def parse_program(text: str):
    p = _Parser(text)
    tree = p.node()
    t = p.peek()
    if t[0] != "eof":
        raise ProgramParseError(f"trailing input {t[1]!r}", t[2])
    return tree


def print_program(tree) -> str:
    op = tree[0]
    if op in ("and", "or"):
        return f"{op}({print_program(tree[1])},{print_program(tree[2])})"
    ref = f"{tree[1][0]}{tree[1][1]}"
    if op in ("attach", "reachable_by_arm"):
        return f"{op}({ref},{tree[2]})"
    if op == "gap":
        return f"gap({ref},{metres_text(tree[2])},{metres_text(tree[3])})"
    return f"{op}({ref})"


def metres_text(cm: int | None) -> str:
    """A `gap` bound as the printer writes it: metres with two decimals, or `inf`."""
    if cm is None:
        return "inf"
    return f"{'-' if cm < 0 else ''}{abs(cm) // 100}.{abs(cm) % 100:02d}"


def program_depth(tree) -> int:
    if tree[0] in ("and", "or"):
        return 1 + max(program_depth(tree[1]), program_depth(tree[2]))
    return 1


def iter_leaves(tree):
    if tree[0] in ("and", "or"):
        yield from iter_leaves(tree[1])
        yield from iter_leaves(tree[2])
    else:
        yield tree


# --------------------------------------------------------------------------
# random programs


def random_leaf(scene, rng: random.Random):
    walls = [("wall", i) for i in range(len(scene.walls))]
    doors = [("obj", i) for i, o in enumerate(scene.objects) if o.kind == "door"]
    furn = [("obj", i) for i, o in enumerate(scene.objects) if o.kind != "door"]
    human = [("obj", i) for i, o in enumerate(scene.objects) if o.holds_humans]
    op = rng.choice(LEAVES)
    if op == "reachable_by_arm" and not human:
        op = rng.choice(("attach", "align", "face", "centred", "near", "far"))
    if op == "reachable_by_arm":
        return (op, rng.choice(human), rng.choice(DIRS))
    pools = [p for p in (walls, doors, furn) if p]
    ref = rng.choice(rng.choice(pools))
    if op == "attach":
        return (op, ref, rng.choice(DIRS))
    if op == "gap":
        lo = rng.randrange(150)
        return (op, ref, lo, None if rng.random() < 0.3 else lo + 1 + rng.randrange(150))
    return (op, ref)


def random_program(scene, rng, max_depth: int = 4, leaf_p: float = 0.35):
    """Seeded random well-formed program tree for `scene` (a loaded Scene).
    `rng` is a random.Random (or an int seed). A leaf has depth 1."""
    if not isinstance(rng, random.Random):
        rng = random.Random(rng)

    def gen(depth_left):
        if depth_left <= 1 or rng.random() < leaf_p:
            return random_leaf(scene, rng)
        return (rng.choice(("and", "or")), gen(depth_left - 1), gen(depth_left - 1))

    return gen(max_depth)
