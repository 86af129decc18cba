#!/usr/bin/env bash
# DEM contact pass on a settled pile, several builds side by side (issue 24): the pile is
# LIGGGHTS's state of benches/liggghts/gen.py's 8,000 spheres after the 20,000 steps of
# benches/dem_vs_liggghts.sh (written once with `write_data`), so that every step timed is a
# step of a pile at rest, with its 18,000 touching pairs: a run of 1,000 steps (1-3 s)
# measures what the last three quarters of the settling bench measure. The binaries run in
# turn, ROUNDS rounds, and the median and the least time of each are printed with its state
# (the hash `brisance bench dem` prints of the final positions and velocities). With
# LIGGGHTS=1, LIGGGHTS runs the same steps of the same pile first in each round (its loop
# time, serial).
#
# Usage: benches/dem_settled.sh BINARY [BINARY ...]
# Environment: ROUNDS (default 10), STEPS (default 1000), N (spheres, default 8000), LIGGGHTS
# (1: time LIGGGHTS too), OUT
# (work folder, default /tmp/dem_settled). Runtime: ROUNDS x binaries x 1-3 s, and about half
# a minute for LIGGGHTS's settling the first time.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROUNDS="${ROUNDS:-10}"
STEPS="${STEPS:-1000}"
N="${N:-8000}"
OUT="${OUT:-/tmp/dem_settled}"
[ "$#" -ge 1 ] || { echo "usage: $0 BINARY [BINARY ...]" >&2; exit 2; }
command -v liggghts >/dev/null || { echo "needs LIGGGHTS (Debian package liggghts)" >&2; exit 2; }
mkdir -p "$OUT"
cd "$OUT"

settled="settled_$N.data"
if [ ! -f "$settled" ]; then
    L="$(python3 "$here/liggghts/gen.py" "$N")"
    cp "$here/liggghts/settle.in" settle.in
    printf 'include settle.in\nwrite_data ${outfile}\n' > settle_write.in
    liggghts -in settle_write.in -var datafile "spheres_$N.data" -var L "$L" -var steps 20000 \
        -var thermo 20000 -var outfile "$settled" -log none > settle_write.log 2>&1
fi

L="$(python3 "$here/liggghts/gen.py" "$N")"
sed -e '/^fix integr/a thermo 1000000' -e '/^compute zmean/d' -e '/^thermo/d' \
    "$here/liggghts/settle.in" > settled_run.in
for r in $(seq "$ROUNDS"); do
    if [ "${LIGGGHTS:-0}" = 1 ]; then
        liggghts -in settled_run.in -var datafile "$settled" -var L "$L" -var steps "$STEPS" \
            -log none > "run_liggghts_$r.log" 2>&1
    fi
    for k in $(seq "$#"); do
        bin="${!k}"
        "$bin" bench dem --data "$settled" --steps "$STEPS" --report "$STEPS" --threads 1 \
            > "run_${k}_$r.log" 2>&1
    done
done

for k in $(seq "$#"); do
    bin="${!k}"
    python3 - "$bin" "$k" "$ROUNDS" <<'EOF'
import re, statistics, sys
bin, k, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
t, states = [], set()
for r in range(1, rounds + 1):
    text = open(f"run_{k}_{r}.log").read()
    t.append(float(re.search(r"seconds=([\d.]+)", text).group(1)))
    states.add(re.search(r"state=([0-9a-f]+)", text).group(1))
print(f"{bin}: median {statistics.median(t):.3f} s, least {min(t):.3f} s, state "
      f"{' '.join(sorted(states))}; runs {' '.join(f'{x:.2f}' for x in t)}")
EOF
done
if [ "${LIGGGHTS:-0}" = 1 ]; then
    python3 - "$ROUNDS" <<'EOF'
import re, statistics, sys
t = [float(re.search(r"Loop time of ([\d.]+)", open(f"run_liggghts_{r}.log").read()).group(1))
     for r in range(1, int(sys.argv[1]) + 1)]
print(f"LIGGGHTS: median {statistics.median(t):.3f} s, least {min(t):.3f} s; "
      f"runs {' '.join(f'{x:.2f}' for x in t)}")
EOF
fi
