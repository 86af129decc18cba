#!/usr/bin/env bash
# The whole test suite: Rust engine and command line, then the Python package.
# About 3-4 minutes on two cores from a fresh clone (most of it compiling).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace --exclude brisance-py
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install --quiet maturin numpy matplotlib pytest vtk
.venv/bin/maturin develop --release --quiet
.venv/bin/python -m pytest tests/python -q
