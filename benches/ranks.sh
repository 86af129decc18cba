#!/usr/bin/env bash
# Runs on MPI ranks against one process, side by side on this machine (BENCHMARKS.md, "Issue
# 25"): `bench gas` at each of PARTICLES with the build without MPI (1 and 2 threads), the MPI
# build on 1 rank (1 and 2 threads) and on 2 ranks of 1 thread, ROUNDS times in turn; then the
# 150 mm air blast at RESOLUTION (2: 100k/850k particles in the whole plate) to AIR_END, on 1
# process of 1 and 2 threads, 1 rank of 1 thread and 2 ranks of 1 thread, with the ranks'
# comm_stats.json kept in OUT; with PACKING, the coarse buried case too (below). Needs both builds (scripts/test_ranks.sh makes the MPI one).
set -euo pipefail
cd "$(dirname "$0")/.."
SERIAL=${SERIAL:-$PWD/target/release/brisance}
MPI=${MPI:-$PWD/target/mpi/release/brisance}
# (--bind-to none: Open MPI pins each rank of a small job to one core, which would leave a
# rank of 2 threads one core)
MPIRUN="mpirun --allow-run-as-root --oversubscribe --bind-to none"
OUT=${OUT:-/tmp/brisance-ranks}
mkdir -p "$OUT"
rate() { grep -E "^ +[0-9]+ +[0-9]+ " | awk '{print $1 ":" $3}' | tr '\n' ' '; }
for n in ${PARTICLES:-1000000}; do
    for round in $(seq "${ROUNDS:-2}"); do
        echo "bench gas $n, round $round (threads or ranks : particle-steps/s)"
        echo "  one process:      $($SERIAL bench gas --particles "$n" --steps 20 --threads 1,2 | rate)"
        echo "  1 rank:           $($MPIRUN -np 1 "$MPI" bench gas --particles "$n" --steps 20 --threads 1,2 | rate)"
        echo "  2 ranks x 1:      $($MPIRUN -np 2 "$MPI" bench gas --particles "$n" --steps 20 --threads 1 | rate)"
    done
done
case=examples/airblast_al6xn_150mm.toml
options=(--resolution "${RESOLUTION:-2}" --set "run.end_time=${AIR_END:-1e-3}" --set "run.particle_end_time=${AIR_END:-1e-3}" --set output.vtk=false --quiet --force)
wall() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(round(d['wall_time_s'],1), 's,', d['steps'], 'steps')" "$1/summary.json"; }
echo "air blast 150 mm at resolution ${RESOLUTION:-2} to ${AIR_END:-1e-3} s"
$SERIAL run $case --out "$OUT/ab_1t" --threads 1 "${options[@]}"; echo "  one process, 1 thread:   $(wall "$OUT/ab_1t")"
$SERIAL run $case --out "$OUT/ab_2t" --threads 2 "${options[@]}"; echo "  one process, 2 threads:  $(wall "$OUT/ab_2t")"
$MPIRUN -np 1 "$MPI" run $case --out "$OUT/ab_1r" --threads 1 "${options[@]}"; echo "  1 rank, 1 thread:        $(wall "$OUT/ab_1r")"
$MPIRUN -np 2 "$MPI" run $case --out "$OUT/ab_2r" --threads 1 "${options[@]}"; echo "  2 ranks x 1 thread:      $(wall "$OUT/ab_2r")"
for d in ab_1r ab_2r; do cmp "$OUT/ab_1t/energy.csv" "$OUT/$d/energy.csv" && echo "  $d: energy.csv as one process's"; done
# the coarse DOB 50 wet case (its box packed once: PACKING=FILE) on one process of one thread
# and on 2 ranks of 1 thread, for the soil's part of benches/scaling_model.py
if [ -n "${PACKING:-}" ]; then
    bur=(examples/buried_m46/dob50_wet.toml --set output.vtk=false --set "dem.packing=$PACKING" --quiet --force)
    echo "buried DOB 50 wet, coarse"
    $SERIAL run "${bur[@]}" --out "$OUT/bur_1t" --threads 1; echo "  one process, 1 thread:   $(wall "$OUT/bur_1t")"
    $MPIRUN -np 2 "$MPI" run "${bur[@]}" --out "$OUT/bur_2r" --threads 1; echo "  2 ranks x 1 thread:      $(wall "$OUT/bur_2r")"
    cmp "$OUT/bur_1t/energy.csv" "$OUT/bur_2r/energy.csv" && echo "  bur_2r: energy.csv as one process's"
fi
