#!/usr/bin/env bash
# DEM speed side by side with LIGGGHTS (issues 6 and 24): Hertz spheres of 2 mm diameter
# (radius 1 mm) dropping onto a floor between four side walls, 8,000, 64,000 and 256,000
# spheres, 20,000 steps of 1e-5 s, the same initial state (benches/liggghts/gen.py: a
# jittered cubic lattice) read by both codes. Runs LIGGGHTS serial and on 2 MPI ranks and
# `brisance bench dem` on 1 and 2 threads, the two codes alternating, PAIRS times per size;
# checks that the mean heights at the end agree within 2%, and prints particle-steps per
# second (the median over the pairs) and the ratio brisance / LIGGGHTS at equal
# thread/rank count.
#
# Runtime on the 2-core machine, per pair: 8,000 spheres about 1.5 minutes, 64,000 about
# 13; 256,000 with STEPS=5000 about 5 (LIGGGHTS serial 76 s, brisance on 1 thread 107 s),
# with the full 20,000 steps not measured (the settled pile's steps cost more than the
# fall's: expect an hour or more). With the defaults (three pairs of the two smaller
# sizes) about 45 minutes; the largest size is asked for by SIZES. For a quick check:
# STEPS=2000 SIZES=8000 PAIRS=1 benches/dem_vs_liggghts.sh (about a minute).
#
# Environment: STEPS (default 20000), SIZES (default "8000 64000"; add 256000 for the third
# size), PAIRS (default 3), OUT (work folder, default /tmp/dem_vs_liggghts), BRISANCE (binary;
# default: built here with cargo, in CARGO_TARGET_DIR or target/), MPI (0: skip the 2-rank
# LIGGGHTS runs).
#
# The same law on both sides: Hertz normal force with restitution damping (e = 0.5, the
# LIGGGHTS / Tsuji damping relation), tangential history spring of Mindlin stiffness with
# Coulomb friction 0.5, E = 5 MPa, nu = 0.3, density 2500 kg/m^3, walls of the grain's own
# material, the normal force clipped at zero (LIGGGHTS `limitForce on`, brisance's default),
# rotations on, no rolling friction. LIGGGHTS rebuilds its neighbour lists with a 0.2 mm skin;
# brisance with a skin of 10% of the contact distance (0.2 mm here), which it grows only
# while its lists last under 5 steps (not in this settling).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
STEPS="${STEPS:-20000}"
SIZES="${SIZES:-8000 64000}"
PAIRS="${PAIRS:-3}"
OUT="${OUT:-/tmp/dem_vs_liggghts}"
MPI="${MPI:-1}"
mkdir -p "$OUT"

# LIGGGHTS: the Debian package, installed if missing
if ! command -v liggghts >/dev/null 2>&1; then
    echo "installing the Debian package liggghts"
    sudo_=""
    [ "$(id -u)" -ne 0 ] && sudo_="sudo"
    $sudo_ apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo_ apt-get install -y -q liggghts
fi

# brisance, release build
if [ -z "${BRISANCE:-}" ]; then
    (cd "$root" && cargo build --release -q -p brisance-cli)
    BRISANCE="${CARGO_TARGET_DIR:-$root/target}/release/brisance"
fi

# how many cores this job gets now: a 1 s busy loop alone, then two at once (other jobs on a
# shared machine take their share: 2.0 means two free cores, 1.0 one)
cores_free() {
    local burn='import time
t = time.time(); s = 0
for i in range(8_000_000): s += i
print(time.time() - t)'
    local t1 t2
    t1="$(python3 -c "$burn")"
    t2="$( (python3 -c "$burn" & python3 -c "$burn"; wait) | sort -n | tail -1)"
    python3 -c "print(f'{2 * $t1 / $t2:.2f}')"
}

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs);" \
    "load average $(cut -d' ' -f1-3 /proc/loadavg); cores free for this job now: $(cores_free)"
echo "liggghts: $(command -v liggghts); brisance: $BRISANCE ($(cd "$root" && git rev-parse --short HEAD 2>/dev/null || echo '?'))"
echo "steps: $STEPS; sizes: $SIZES; pairs: $PAIRS; logs in $OUT"

cd "$OUT"
cp "$here/liggghts/settle.in" settle.in
thermo=$((STEPS / 4))
for n in $SIZES; do
    L="$(python3 "$here/liggghts/gen.py" "$n")"
    data="spheres_$n.data"
    echo "== $n spheres (box side $L m)"
    for p in $(seq "$PAIRS"); do
        echo "   pair $p: LIGGGHTS serial"
        liggghts -in settle.in -var datafile "$data" -var L "$L" -var steps "$STEPS" \
            -var thermo "$thermo" -log none > "lig_${n}_1_$p.log" 2>&1 || echo "   (LIGGGHTS serial failed)"
        if [ "$MPI" != "0" ] && command -v mpirun >/dev/null 2>&1; then
            echo "   pair $p: LIGGGHTS on 2 MPI ranks"
            mpirun -np 2 --allow-run-as-root --oversubscribe liggghts -in settle.in \
                -var datafile "$data" -var L "$L" -var steps "$STEPS" -var thermo "$thermo" \
                -log none > "lig_${n}_2_$p.log" 2>&1 || echo "   (LIGGGHTS on 2 ranks failed)"
        fi
        echo "   pair $p: brisance bench dem, 1 and 2 threads"
        "$BRISANCE" bench dem --data "$data" --steps "$STEPS" --report "$thermo" --threads 1,2 \
            > "bri_${n}_$p.log" 2>&1 || echo "   (brisance failed)"
        grep -E "stable step|threads [0-9]:|bitwise" "bri_${n}_$p.log" | sed 's/^/   /' || true
    done
done

echo "after the runs: load average $(cut -d' ' -f1-3 /proc/loadavg); cores free now: $(cores_free)"
STEPS="$STEPS" SIZES="$SIZES" PAIRS="$PAIRS" python3 - <<'EOF'
import os, re, statistics
steps = int(os.environ["STEPS"])
pairs = range(1, int(os.environ["PAIRS"]) + 1)
rows, ok = [], True

def liggghts(path):
    """(particle-steps/s, final mean z) of a LIGGGHTS log, or None."""
    try:
        text = open(path).read()
    except OSError:
        return None
    m = re.search(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    if not m:
        return None
    t, s, n = float(m.group(1)), int(m.group(3)), int(m.group(4))
    z = None
    for line in text.splitlines():
        w = line.split()
        if len(w) == 4 and w[0] == str(s):
            try:
                z = float(w[3])
            except ValueError:
                pass
    return n * s / t, z

def brisance(path):
    """{threads: (particle-steps/s, final mean z)} of a brisance log."""
    out = {}
    try:
        for line in open(path):
            if line.startswith("RESULT"):
                kv = dict(w.split("=", 1) for w in line.split()[1:])
                out[int(kv["threads"])] = (float(kv["sphere_steps_per_s"]), float(kv["zmean"]))
    except OSError:
        pass
    return out

def median(runs):
    """(median speed, mean z of the first run), or None without runs."""
    runs = [r for r in runs if r]
    if not runs:
        return None
    return statistics.median(r[0] for r in runs), runs[0][1]

for n in os.environ["SIZES"].split():
    bri_runs = [brisance(f"bri_{n}_{p}.log") for p in pairs]
    for th in (1, 2):
        lg = median([liggghts(f"lig_{n}_{th}_{p}.log") for p in pairs])
        b = median([r.get(th) for r in bri_runs])
        ratio = b[0] / lg[0] if (b and lg) else None
        agree = None
        if b and lg and lg[1] is not None:
            agree = abs(b[1] - lg[1]) <= 0.02 * abs(lg[1])
            ok = ok and agree
        rows.append((n, th, lg, b, ratio, agree))

f = lambda x, fmt: fmt.format(x) if x is not None else "n/a"
print()
print(f"medians over {len(pairs)} pair(s)")
print(f"| spheres | threads/ranks | LIGGGHTS particle-steps/s | brisance particle-steps/s | ratio | mean z LIGGGHTS, mm | mean z brisance, mm | within 2% |")
print("|---|---|---|---|---|---|---|---|")
for n, th, lg, b, ratio, agree in rows:
    print(f"| {n} | {th} | {f(lg and lg[0], '{:.3e}')} | {f(b and b[0], '{:.3e}')} | "
          f"{f(ratio, '{:.2f}')} | {f(lg and lg[1] and lg[1] * 1e3, '{:.3f}')} | "
          f"{f(b and b[1] * 1e3, '{:.3f}')} | {'n/a' if agree is None else ('yes' if agree else 'NO')} |")
print()
print("mean heights agree within 2%:" , "yes" if ok else "NO")
EOF
