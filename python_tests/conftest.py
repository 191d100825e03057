"""Shared fixtures for the Rust-vs-reference executor tests.

Environment:
  PLACER_BIN         the binary (default <repo>/target/release/placer)
  PLACER_CATEGORIES  category table the binary embeds (default
                     <repo>/data/default/categories.json, then
                     <repo>/../shared/data/world-v1/categories.json)
  PLACER_VAL_PAIRS   placer-pair/1 folder (default
                     <repo>/../shared/data/world-v1/pairs/val, then
                     <repo>/data/default/pairs/val)
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_executor as R  # noqa: E402
from _paths import FIXTURE_SCENES, REPO, categories_path, placer_bin, val_pairs_dir  # noqa: E402


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def placer() -> Path:
    b = placer_bin()
    if not b.exists():
        pytest.skip(f"placer binary not found at {b} (build it: cargo build --release, or set PLACER_BIN)")
    return b


@pytest.fixture(scope="session")
def categories() -> dict:
    p = categories_path()
    if p is None or not p.exists():
        pytest.fail("category table not found: set PLACER_CATEGORIES or add data/default/categories.json")
    embedded = REPO / "data" / "default" / "categories.json"
    return R.load_categories(p, R.load_tucks(embedded) if embedded.exists() else None)


@pytest.fixture(scope="session")
def val_pairs() -> list:
    d = val_pairs_dir()
    if d is None or not d.is_dir():
        pytest.fail("val pairs not found: set PLACER_VAL_PAIRS (placer-pair/1 folder)")
    pairs = [json.loads(f.read_text()) | {"_path": str(f)} for f in sorted(d.glob("*.json"))]
    if not pairs:
        pytest.fail(f"no *.json pairs in {d}")
    return pairs


@pytest.fixture(scope="session")
def fixture_scenes() -> list:
    files = sorted(FIXTURE_SCENES.glob("*.json"))
    if not files:
        pytest.fail(f"no fixture scenes in {FIXTURE_SCENES}")
    return [(f, json.loads(f.read_text())) for f in files]


def run_placer(binary, *args, timeout=120):
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, timeout=timeout)


def load_mask(path) -> np.ndarray:
    m = np.load(path, allow_pickle=False)
    assert m.dtype in (np.uint8, np.bool_), f"{path}: dtype {m.dtype}, expected uint8 or bool"
    assert m.ndim == 3 and m.shape[0] == 4, f"{path}: shape {m.shape}, expected [4, H, W]"
    if m.dtype == np.uint8:
        assert m.max(initial=0) <= 1, f"{path}: values other than 0/1"
    return m.astype(bool)


def mask_diff(got: np.ndarray, want: np.ndarray):
    """None when identical, else a description with the first differing [k, i, j]."""
    if got.shape != want.shape:
        return f"shape {got.shape} (rust) vs {want.shape} (reference)"
    diff = np.argwhere(got != want)
    if diff.size == 0:
        return None
    k, i, j = (int(v) for v in diff[0])
    return (f"{len(diff)} cells differ; first [k={k}, i={i}, j={j}]: rust={int(got[k, i, j])} "
            f"reference={int(want[k, i, j])} (rust set {int(got.sum())}, reference set {int(want.sum())})")
