#!/usr/bin/env bash
# Every test of the project: formatting and lints, the Rust workspace, a
# compile check of the GPU backend, then the Python checks that compare
# `placer` against the independent NumPy reference, the Python package
# against the binary, and the web app in a browser. Installs the Python
# packages into .venv (made here) on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo fmt --all --check
cargo build --release --locked
cargo test --release --locked --workspace
cargo clippy --locked --workspace --all-targets -- -D warnings
# No GPU here: compiling the wgpu backend is what keeps it from rotting.
cargo check --locked -p placer-model --features wgpu

# The browser test drives Debian's Chromium through its WebDriver.
if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y -q chromium chromium-driver >/dev/null ||
        { $sudo apt-get update -q >/dev/null && $sudo apt-get install -y -q chromium chromium-driver >/dev/null; }
fi

# The Khronos glTF validator (npm, pinned by tools/gltf-validator/package-lock.json)
# checks what `placer export` writes (python_tests/test_export.py).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y -q nodejs npm >/dev/null ||
        { $sudo apt-get update -q >/dev/null && $sudo apt-get install -y -q nodejs npm >/dev/null; }
fi
npm ci --prefix tools/gltf-validator --no-audit --no-fund --silent

if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r python_tests/requirements.txt
# The Python package, built in this workspace's target folder (only the
# PyO3 crates and the package itself compile here).
VIRTUAL_ENV="$PWD/.venv" .venv/bin/maturin develop --quiet --release -m crates/placer-py/Cargo.toml
PLACER_BIN="$PWD/target/release/placer" .venv/bin/python -m pytest -q python_tests
