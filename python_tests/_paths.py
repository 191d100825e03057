"""Where the tests, the bench and the bench-set generator find their inputs.

Only environment variables and paths relative to the repository are used.
"""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def placer_bin() -> Path:
    env = os.environ.get("PLACER_BIN")
    return Path(env) if env else REPO / "target" / "release" / "placer"


def _first_existing(cands):
    for c in cands:
        if c is not None and c.exists():
            return c
    return None


def categories_path() -> Path | None:
    """The table the Rust binary embeds (world-v1's categories.json)."""
    env = os.environ.get("PLACER_CATEGORIES")
    if env:
        return Path(env)
    return _first_existing([
        REPO / "data" / "default" / "categories.json",
        REPO.parent / "shared" / "data" / "world-v1" / "categories.json",
    ])


def val_pairs_dir() -> Path | None:
    env = os.environ.get("PLACER_VAL_PAIRS")
    if env:
        return Path(env)
    return _first_existing([
        REPO.parent / "shared" / "data" / "world-v1" / "pairs" / "val",
        REPO / "data" / "default" / "pairs" / "val",
    ])


FIXTURE_SCENES = REPO / "fixtures" / "scenes"
BENCH_DIR = REPO / "fixtures" / "bench"
