#!/usr/bin/env bash
# The cost of one MPI rank against the build without MPI, in instructions, not seconds: this
# machine's wall times swing by half from one run to the next, so the issue's 3% cannot be
# read from them. Valgrind's callgrind counts the instructions each build executes for
# `bench gas`, once with STEPS_A and once with STEPS_B timed steps after the same warm-up; the
# difference over STEPS_B - STEPS_A is the instructions of one step, without the start-up
# (MPI_Init, the seeding). Needs valgrind (Debian `valgrind`), both builds and Open MPI.
#   PARTICLES=100000 bash benches/rank_overhead.sh
set -euo pipefail
cd "$(dirname "$0")/.."
SERIAL=${SERIAL:-target/release/brisance}
MPI=${MPI:-target/mpi/release/brisance}
PARTICLES=${PARTICLES:-100000}
WARMUP=${WARMUP:-2e-5}
STEPS_A=${STEPS_A:-4}
STEPS_B=${STEPS_B:-12}
OUT=$(mktemp -d)
MPIRUN="mpirun --allow-run-as-root --oversubscribe --bind-to none -np 1"
# total instructions of one callgrind run (the "summary:" line of its output file)
instructions() { grep '^summary:' "$1" | awk '{print $2}'; }
run() { # name, steps, command...
    local name=$1 steps=$2
    shift 2
    "$@" valgrind --tool=callgrind --callgrind-out-file="$OUT/$name-$steps.out" \
        "${BIN[@]}" bench gas --particles "$PARTICLES" --warmup "$WARMUP" --steps "$steps" \
        --threads 1 >/dev/null 2>&1
    instructions "$OUT/$name-$steps.out"
}
declare -A per_step
for name in process rank; do
    if [ $name = process ]; then BIN=("$SERIAL"); launch=(env); else BIN=("$MPI"); launch=($MPIRUN); fi
    a=$(run $name $STEPS_A "${launch[@]}")
    b=$(run $name $STEPS_B "${launch[@]}")
    per_step[$name]=$(( (b - a) / (STEPS_B - STEPS_A) ))
    echo "$name: $a instructions with $STEPS_A steps, $b with $STEPS_B: ${per_step[$name]} a step"
done
python3 -c "import sys; p, r = map(int, sys.argv[1:]); print(f'one rank / one process, instructions a step: {r / p:.4f}')" \
    "${per_step[process]}" "${per_step[rank]}"
rm -rf "$OUT"
