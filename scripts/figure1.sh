#!/usr/bin/env bash
# The seed's Figure 1: TNT in a closed rigid sphere, PBM against CPM, energy curves as a PNG.
# About 20 s on two cores after the build. Needs the Python package (scripts/test.sh makes .venv).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p brisance-cli
out=${1:-results/figure1}
for m in pbm cpm; do
  ./target/release/brisance run examples/closed_vessel_tnt.toml --out "$out/$m" --set gas.model=$m --set output.vtk=false --force --quiet
done
[ -x .venv/bin/python ] || { python3 -m venv .venv; .venv/bin/pip install --quiet maturin numpy matplotlib; .venv/bin/maturin develop --release --quiet; }
.venv/bin/python -m brisance.plots energy "$out/pbm" "$out/cpm" --labels PBM CPM --title "TNT in a closed rigid sphere" --out "$out/energy.png"
echo "wrote $out/energy.png"
