#!/usr/bin/env bash
# The air-blast validation (Teng 2016 Table 4; docs/validation/airblast-plates.md): the
# three stand-offs at a resolution factor (1 = the paper's converged 50,000 explosive /
# 425,000 air particles; 0.5 = 25k / 212k; 2 = 100k / 850k), then a Markdown report with
# plots in results/airblast_F/report.md. Needs the Python package (bash scripts/test.sh
# sets up .venv). Run times on the 2-core machine are in docs/validation/airblast-plates.md.
set -euo pipefail
cd "$(dirname "$0")/.."
f=${1:-1}
[ -x .venv/bin/python ] || { python3 -m venv .venv && .venv/bin/pip install --quiet maturin numpy matplotlib; }
VIRTUAL_ENV=$PWD/.venv .venv/bin/maturin develop --release --quiet
.venv/bin/python -m brisance.report airblast --resolution "$f" --out "results/airblast_$f" "${@:2}"
