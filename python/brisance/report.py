"""Validation reports.

    python -m brisance.report airblast --resolution 1 --out results/airblast

runs the air-blast example (150 g C-4 on a clamped 3.4 mm AL-6XN plate, Teng 2016
Table 4; docs/validation/airblast-plates.md) at the three stand-offs 150, 200 and 250 mm,
with one model for all three, and writes `report.md` with the deflection and impulse
histories (PNG), a table of brisance against the tests and the paper's PBM, the errors and
the wall times. `--resolution 1` is the paper's converged 50,000 / 425,000 particles.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from . import read_results, run
from .plots import plot_plate

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "airblast_al6xn_150mm.toml"

# Teng 2016, Table 4: permanent centre deflection, mm (test, PBM at 25k/50k/100k/200k)
TABLE4 = {
    150: (17.0, [17.48, 17.03, 16.92, 17.13]),
    200: (12.7, [13.65, 14.36, 14.69, 14.61]),
    250: (11.3, [11.39, 11.04, 11.13, 11.08]),
}
PAPER_RESOLUTIONS = [0.5, 1.0, 2.0, 4.0]  # 25k, 50k, 100k, 200k explosive particles


def _paper_pbm(standoff: int, resolution: float) -> Optional[float]:
    for r, v in zip(PAPER_RESOLUTIONS, TABLE4[standoff][1]):
        if abs(r - resolution) < 1e-9:
            return v
    return None


def airblast(resolution: float, out: Path, standoffs: Sequence[int], threads: Optional[int],
             sets: Sequence[str], reuse: bool = False) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    results = []
    for r_mm in standoffs:
        d = out / f"standoff_{r_mm}mm"
        t0 = time.time()
        if reuse and (d / "summary.json").exists():
            res = read_results(d)
            wall = res.summary["wall_time_s"]
        else:
            res = run(
                str(EXAMPLE),
                out=str(d),
                resolution=resolution,
                set=[f"charges.0.geometry.center=[0, 0, {-r_mm / 1000}]", "output.vtk=false",
                     *sets],
                threads=threads,
                force=True,
            )
            wall = time.time() - t0
        s = res.summary
        results.append(res)
        test, _ = TABLE4[r_mm]
        perm = s["center_residual_deflection_m"] * 1e3
        rows.append({
            "standoff_mm": r_mm,
            "test_mm": test,
            "paper_pbm_mm": _paper_pbm(r_mm, resolution),
            "brisance_mm": perm,
            "error_pct": 100 * (perm / test - 1),
            "max_mm": s["center_max_deflection_m"] * 1e3,
            # quarter model: the whole plate takes four times the quarter's impulse
            "impulse_Ns": 4 * s["plate_impulse_Ns"],
            "ring_down_period_ms": s["shells"][0]["ring_down_period_s"] * 1e3,
            "explosive_particles": 4 * s["explosive_particles"],
            "air_particles": 4 * s["air_particles"],
            "rung_down": s["rung_down"],
            "ledger": s["energy_drift"],
            "wall_s": wall,
            "steps": s["steps"],
        })
        print(f"{r_mm} mm: permanent {perm:.2f} mm (test {test}), wall {wall:.0f} s",
              flush=True)
    plot_plate(results, [f"R = {r} mm" for r in standoffs], out / "plate.png",
               title="150 g C-4 on 3.4 mm AL-6XN (quarter model; impulse of the quarter)")
    (out / "report.json").write_text(json.dumps(rows, indent=1) + "\n")
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=EXAMPLE.parent).stdout.strip()
    except OSError:
        commit = "?"
    r0 = rows[0]
    lines = [
        "# Air blast on AL-6XN plates (Teng 2016, Table 4)",
        "",
        f"brisance {s['brisance_version']} (commit {commit}), `python -m brisance.report airblast"
        f" --resolution {resolution:g}`: {r0['explosive_particles']:,} explosive and about "
        f"{r0['air_particles']:,} air particles in the whole model (a quarter is run), "
        f"{threads or os.cpu_count()} threads. One model for all stand-offs: only the charge "
        "position changes. Case and parameters: docs/validation/airblast-plates.md.",
        "",
        "| R (mm) | test (mm) | paper PBM, same resolution (mm) | brisance permanent (mm) |"
        " error vs test | brisance max (mm) | impulse, whole plate (N s) | ring-down period (ms)"
        " | ledger | wall (s) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paper = f"{r['paper_pbm_mm']:.2f}" if r["paper_pbm_mm"] is not None else "-"
        lines.append(
            f"| {r['standoff_mm']} | {r['test_mm']} | {paper} | {r['brisance_mm']:.2f} | "
            f"{r['error_pct']:+.1f}% | {r['max_mm']:.2f} | {r['impulse_Ns']:.1f} | "
            f"{r['ring_down_period_ms']:.2f} | {r['ledger']:.1e} | {r['wall_s']:.0f} |"
        )
    lines += [
        "",
        "Permanent deflection: the centre after the particle phase (10 ms) and the ring-down"
        " with mass-proportional damping at twice the measured fundamental frequency.",
        "",
        "![deflection and impulse](plate.png)",
        "",
    ]
    md = out / "report.md"
    md.write_text("\n".join(lines))
    return md


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m brisance.report",
                                 description="Validation reports of brisance.")
    ap.add_argument("which", choices=["airblast"])
    ap.add_argument("--resolution", type=float, default=1.0,
                    help="particle count factor (1: 50k explosive / 425k air, the paper's converged)")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--standoffs", type=int, nargs="+", default=[150, 200, 250],
                    choices=[150, 200, 250])
    ap.add_argument("--threads", type=int)
    ap.add_argument("--set", action="append", default=[], help="extra KEY=VALUE overrides")
    ap.add_argument("--reuse", action="store_true",
                    help="report the runs already in OUT (standoff_*mm with a summary.json)")
    a = ap.parse_args(argv)
    md = airblast(a.resolution, a.out, a.standoffs, a.threads, a.set, a.reuse)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
