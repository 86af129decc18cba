#!/usr/bin/env bash
# The whole test suite: Rust engine and command line, the same runs on 1 to 4 MPI ranks
# (scripts/test_ranks.sh, which builds the MPI binary), then the Python package.
# 14 min 47 s on two cores from a fresh clone on 2026-12-25 (Open MPI already installed),
# 13 min 3 s with the dependencies already built; the MPI build is a second build of the
# engine and its dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace --exclude brisance-py
# the same numbers on 1 to 4 MPI ranks (installs Open MPI where it is missing)
bash scripts/test_ranks.sh
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install --quiet maturin numpy matplotlib pytest vtk
.venv/bin/maturin develop --release --quiet
BRISANCE_MPI_BIN="$PWD/target/mpi/release/brisance" .venv/bin/python -m pytest tests/python -q
