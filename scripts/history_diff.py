#!/usr/bin/env python3
"""The largest relative change of each column of each history between two results folders.

    python3 scripts/history_diff.py OLD_DIR NEW_DIR [--all]

For every CSV file both folders hold (energy.csv, sensors.csv, front.csv, nodes.csv), it
reads the rows (lines starting with '#' are comments), pairs them by position, and prints
for each column that changed the largest |new - old| / max(|old|, |new|) over the rows,
the row where it is largest and the two values there, then the largest |new - old| of the
column against the largest |old| of the column (a change that is large relative to a value
near zero, such as a ledger residual of round-off, is small against the column's scale);
`--all` prints the unchanged columns too. A file whose header or row count differs is reported as such. Exit status 0 when
nothing differs, 1 otherwise.
"""

import csv
import os
import sys


def read(path):
    with open(path, newline="") as f:
        lines = [line for line in f if not line.startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], rows[1:]


def relative(a, b):
    if a == b:
        return 0.0
    scale = max(abs(a), abs(b))
    if scale == 0.0 or scale != scale:  # NaN on one side only
        return float("inf")
    return abs(b - a) / scale


def compare(name, old, new, show_all):
    head_a, rows_a = read(old)
    head_b, rows_b = read(new)
    if head_a != head_b:
        print(f"{name}: the columns differ")
        return True
    if len(rows_a) != len(rows_b):
        print(f"{name}: {len(rows_a)} rows against {len(rows_b)}")
        return True
    changed = False
    print(f"{name} ({len(rows_a)} rows)")
    print(f"  {'column':40s} {'max rel.':>10s}  {'max |d|':>10s} {'max |old|':>10s}  where rel. is largest")
    for k, col in enumerate(head_a):
        worst, at, largest = 0.0, None, 0.0
        scale = max(abs(float(r[k])) for r in rows_a) if rows_a else 0.0
        for r, (ra, rb) in enumerate(zip(rows_a, rows_b)):
            if ra[k] == rb[k]:
                continue
            a, b = float(ra[k]), float(rb[k])
            largest = max(largest, abs(b - a))
            d = relative(a, b)
            if at is None or d > worst:
                worst, at = d, r
        if at is not None:
            changed = True
            print(
                f"  {col:40s} {worst:10.3e}  {largest:10.3e} {scale:10.3e}"
                f"  row {at}: {rows_a[at][k]} -> {rows_b[at][k]}"
            )
        elif show_all:
            print(f"  {col:40s} {'same':>10s}")
    if not changed:
        print("  every column the same")
    return changed


def main():
    args = [a for a in sys.argv[1:] if a != "--all"]
    if len(args) != 2:
        sys.exit(__doc__)
    show_all = "--all" in sys.argv
    old, new = args
    names = sorted(
        f for f in os.listdir(old) if f.endswith(".csv") and os.path.isfile(os.path.join(new, f))
    )
    changed = False
    for f in names:
        changed |= compare(f, os.path.join(old, f), os.path.join(new, f), show_all)
    sys.exit(1 if changed else 0)


if __name__ == "__main__":
    main()
