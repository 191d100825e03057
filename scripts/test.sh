#!/usr/bin/env bash
# Every test of the project: the Rust workspace, then the Python checks that
# compare `placer` against the independent NumPy reference. Installs the
# Python packages into .venv (made here) on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release --locked
cargo test --release --locked --workspace

if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r python_tests/requirements.txt
PLACER_BIN="$PWD/target/release/placer" .venv/bin/python -m pytest -q python_tests
