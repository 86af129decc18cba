#!/usr/bin/env bash
# Build brisance and run the flagship example: 15 kg TNT in free air (the seed paper's
# Figure 2), octant at the validation base resolution: 125,000 explosive + 679,408 air
# particles (804,408 in all; the air is equal-mass at 1.275 kg/m^3, as
# `brisance validate examples/free_air_tnt_15kg.toml` prints). About 45 s on two cores
# (41-43 s measured, examples/reference/README.md) after a 1-2 minute build.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p brisance-cli
out=${1:-results/free_air_tnt_15kg}
./target/release/brisance run examples/free_air_tnt_15kg.toml --out "$out" --force
echo "results in $out (energy.csv, sensors.csv, front.csv, summary.json, particles.pvd for ParaView)"
