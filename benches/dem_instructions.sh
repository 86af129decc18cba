#!/usr/bin/env bash
# Instructions and first-level data-cache misses per step of the DEM contact pass on the
# settled pile of benches/dem_settled.sh, counted by valgrind's cachegrind (its model of a
# 32 KiB instruction and 48 KiB data cache, 64-byte lines): several brisance builds and
# LIGGGHTS on the same pile. The counts do not depend on the machine's load, so changes of
# a few per cent that the timings of this 2-core machine cannot tell apart show here; they
# are counts, not times (a miss or a square root costs more than an addition).
#
# Each code runs 50 and 250 steps; the difference over 200 steps removes the start (reading
# the data file, the first list). One thread, one MPI rank.
#
# Usage: benches/dem_instructions.sh BINARY [BINARY ...]
# Environment: N (spheres, default 8000), OUT (work folder, default /tmp/dem_settled, where
# dem_settled.sh keeps the settled pile). Runtime: about a minute per code (valgrind runs
# 30-50 times slower than the code).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
N="${N:-8000}"
OUT="${OUT:-/tmp/dem_settled}"
[ "$#" -ge 1 ] || { echo "usage: $0 BINARY [BINARY ...]" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "needs valgrind (Debian package valgrind)" >&2; exit 2; }
settled="$OUT/settled_$N.data"
[ -f "$settled" ] || { echo "no $settled: run benches/dem_settled.sh once first" >&2; exit 2; }
cd "$OUT"

count() { # name, steps, command...
    local name="$1" steps="$2"
    shift 2
    valgrind --tool=cachegrind --cache-sim=yes --cachegrind-out-file=/dev/null "$@" \
        > "cg_${name}_$steps.log" 2>&1
}

report() { # name
    python3 - "$1" <<'EOF'
import re, sys
name = sys.argv[1]
def read(steps):
    t = open(f"cg_{name}_{steps}.log").read()
    get = lambda k: int(re.search(k + r":\s+([\d,]+)", t).group(1).replace(",", ""))
    return get(r"I\s+refs"), get(r"D1\s+misses")
(i0, m0), (i1, m1) = read(50), read(250)
print(f"{name}: {(i1 - i0) / 200 / 1e6:.3f}M instructions and {(m1 - m0) / 200 / 1e3:.1f}k D1 misses a step")
EOF
}

if command -v liggghts >/dev/null; then
    L="$(python3 "$here/liggghts/gen.py" "$N")"
    sed -e '/^fix integr/a thermo 1000' -e '/^compute zmean/d' -e '/^thermo/d' \
        "$here/liggghts/settle.in" > settled_run.in
    for steps in 50 250; do
        count liggghts "$steps" liggghts -in settled_run.in -var datafile "$settled" -var L "$L" \
            -var steps "$steps" -log none
    done
    report liggghts
fi
for k in $(seq "$#"); do
    bin="${!k}"
    for steps in 50 250; do
        count "brisance_$k" "$steps" "$bin" bench dem --data "$settled" --steps "$steps" \
            --report "$steps" --threads 1
    done
    echo -n "($bin) "
    report "brisance_$k"
    grep -o "state=[0-9a-f]*" "cg_brisance_${k}_250.log"
done
