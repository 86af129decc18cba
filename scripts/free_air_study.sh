#!/usr/bin/env bash
# Validation case B (15 kg TNT, free air): front radius, peak air density and the radius
# holding 99% of the explosive mass at 0.4 ms, against resolution (explosive particles in the
# octant), for CPM-A / CPM-B, and for the numerical parameters at the shipped resolution.
# Prints Markdown tables. About 12 minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p brisance-cli -q
b=./target/release/brisance
work=${1:-results/free_air_study}
mkdir -p "$work"
echo "| explosive particles (octant) | air particles | model | steps | front (m) | peak air density (rho0) | at (m) | 99% explosive (m) | wall (s) |"
echo "|---|---|---|---|---|---|---|---|---|"
row() {
  local name=$1; shift
  local dir="$work/$name"
  local t0=$(date +%s.%N)
  $b run examples/free_air_tnt_15kg.toml --out "$dir" --quiet --force --set output.vtk=false --set run.end_time=0.4e-3 "$@"
  local t1=$(date +%s.%N)
  python3 - "$dir" "$t0" "$t1" <<'PY'
import csv, json, sys
d, wall = sys.argv[1], float(sys.argv[3]) - float(sys.argv[2])
s = json.load(open(f"{d}/summary.json"))
row = [r for r in csv.DictReader(open(f"{d}/front.csv")) if abs(float(r["time_s"]) - 4e-4) < 1e-12][0]
print(f"| {s['explosive_particles']} | {s['air_particles']} | {s['model']} | {s['steps']} | {float(row['radius_m']):.3f} | "
      f"{float(row['peak_air_density_kg_m3'])/1.275:.2f} | {float(row['peak_air_density_radius_m']):.3f} | {float(row['he_99_radius_m']):.3f} | {wall:.1f} |")
PY
}
for n in 4000 16000 64000 125000 256000; do row "pbm_$n" --set charges.0.n_particles=$n; done
row cpm_particle --set gas.model=cpm
row cpm_pair --set gas.model=cpm --set gas.cpm_frame=pair
echo
echo "Sensitivity at the shipped resolution:"
echo
echo "| explosive particles (octant) | air particles | model | steps | front (m) | peak air density (rho0) | at (m) | 99% explosive (m) | wall (s) |"
echo "|---|---|---|---|---|---|---|---|---|"
for s in gas.cell_factor=0.7 gas.cell_factor=1.5 run.cell_courant=0.25 gas.air_mean_free_path=0.15 gas.air_mean_free_path=0.6 gas.relaxation_number=5; do
  echo -n "$s "
  row "sens_$s" --set "$s"
done
