#!/usr/bin/env bash
# The whole test suite: Rust engine and command line, then the Python package.
# About 9 minutes on two cores (most of it compiling; 8 min 55 s on 2026-12-23 after a
# change to the build settings, 404 s in CI before it).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace --exclude brisance-py
# the same numbers on 1 to 4 MPI ranks (installs Open MPI where it is missing)
bash scripts/test_ranks.sh
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install --quiet maturin numpy matplotlib pytest vtk
.venv/bin/maturin develop --release --quiet
BRISANCE_MPI_BIN="$PWD/target/mpi/release/brisance" .venv/bin/python -m pytest tests/python -q
