#!/usr/bin/env bash
# The buried-charge validation (Teng 2016 Table 6; docs/validation/buried-charge.md): the
# four cases of examples/buried_m46 (packing the sand first where a packing file is
# missing), then a Markdown report with plots in results/buried/report.md. Needs the Python
# package (bash scripts/test.sh sets up .venv). Extra arguments go to
# `python -m brisance.report buried` (e.g. --cases dob50_wet, --reuse). Run times on the
# 2-core machine are in docs/validation/buried-charge.md.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || { python3 -m venv .venv && .venv/bin/pip install --quiet maturin numpy matplotlib; }
VIRTUAL_ENV=$PWD/.venv .venv/bin/maturin develop --release --quiet
.venv/bin/python -m brisance.report buried --out results/buried "$@"
