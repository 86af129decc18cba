"""Validation reports.

    python -m brisance.report airblast --resolution 1 --out results/airblast

runs the air-blast example (150 g C-4 on a clamped 3.4 mm AL-6XN plate, Teng 2016
Table 4; docs/validation/airblast-plates.md) at the three stand-offs 150, 200 and 250 mm,
with one model for all three, and writes `report.md` with the deflection and impulse
histories (PNG), a table of brisance against the tests and the paper's PBM, the errors and
the wall times. `--resolution 1` is the paper's converged 50,000 / 425,000 particles.

    python -m brisance.report buried --out results/buried

runs the four buried-charge cases of examples/buried_m46 (0.75 kg m/46 under 0, 50 and
150 mm of wet sand and 50 mm of dry sand, 250 mm below an 8 mm Weldox 700E plate; Teng 2016
Table 6; docs/validation/buried-charge.md), packing the sand first where its packing file
is missing, and writes the same kind of report with the trends of the paper.

The decks are the repository's `examples/` (`airblast_al6xn_150mm.toml`, `buried_m46/`):
`--examples DIR` names that folder; without it the report takes the checkout's own when the
package runs from one (`maturin develop`, `PYTHONPATH=python`), else `./examples` in the
working directory. A package installed with pip has no decks (decision D43): pass
`--examples` with the `examples/` folder of a brisance checkout or source archive. The
buried cases write their packings beside the decks, so that folder must be writable.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence

from . import read_results, run
from .plots import plot_plate

# the validation decks, relative to the examples folder
AIRBLAST_DECK = "airblast_al6xn_150mm.toml"
BURIED_DIR = "buried_m46"
# the examples folder of the checkout this file is in (python/brisance/report.py), if it is
CHECKOUT_EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


class DecksNotFound(FileNotFoundError):
    """The validation decks are not where the report looked."""


def examples_dir(given: Optional[Path] = None, deck: str = AIRBLAST_DECK) -> Path:
    """The examples folder that holds `deck`: `given` (the --examples option), else the
    checkout's examples/ when this package runs from a checkout, else ./examples in the
    working directory. Raises DecksNotFound, saying where it looked, when none has it."""
    tried = [Path(given)] if given is not None else [CHECKOUT_EXAMPLES, Path.cwd() / "examples"]
    for d in tried:
        if (d / deck).exists():
            return d.resolve()
    where = ", ".join(str(d) for d in tried)
    raise DecksNotFound(
        f"the validation deck {deck} is not in {where}. The decks are not installed with the"
        " package: pass --examples DIR (examples= from Python) with the examples/ folder of"
        " a brisance checkout or source archive")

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


def _engines(summaries: Sequence[Mapping[str, Any]], names: Sequence[str]) -> str:
    """Which engine made the runs, from their summaries: one commit, or each commit with
    the runs it made (runs from before the commit was recorded say so)."""
    by: Dict[str, list] = {}
    for s, n in zip(summaries, names):
        by.setdefault(s.get("brisance_commit", "not recorded"), []).append(n)
    if len(by) == 1:
        return f"engine commit {next(iter(by))}"
    return "engine commits " + "; ".join(f"{c} ({', '.join(ns)})" for c, ns in by.items())


def airblast(resolution: float, out: Path, standoffs: Sequence[int], threads: Optional[int],
             sets: Sequence[str], reuse: bool = False,
             examples: Optional[Path] = None) -> Path:
    deck = None
    if not (reuse and all((out / f"standoff_{r}mm" / "summary.json").exists()
                          for r in standoffs)):
        # found before the first run, so that a missing deck stops the report at once
        deck = examples_dir(examples, AIRBLAST_DECK) / AIRBLAST_DECK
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
                str(deck),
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
            "commit": s.get("brisance_commit"),
            "wall_s": wall,
            "steps": s["steps"],
        })
        print(f"{r_mm} mm: permanent {perm:.2f} mm (test {test}), wall {wall:.0f} s",
              flush=True)
    plot_plate(results, [f"R = {r} mm" for r in standoffs], out / "plate.png",
               title="150 g C-4 on 3.4 mm AL-6XN (quarter model; impulse of the quarter)")
    (out / "report.json").write_text(json.dumps(rows, indent=1) + "\n")
    engines = _engines([r.summary for r in results], [f"{r} mm" for r in standoffs])
    r0 = rows[0]
    lines = [
        "# Air blast on AL-6XN plates (Teng 2016, Table 4)",
        "",
        f"brisance {s['brisance_version']} ({engines}), `python -m brisance.report airblast"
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


# Teng 2016, Table 6: (delta_max test, num; delta_res test, num; impulse test, num), mm, N s
TABLE6 = {
    "dob0_wet": (92.2, 98.4, 84.6, 96.5, 1990, 2202),
    "dob50_wet": (102.5, 102.0, 91.8, 100.5, 2623, 2954),
    "dob50_dry": (92.2, 94.8, 82.2, 93.0, 2205, 2888),
    "dob150_wet": (72.3, 74.0, 59.4, 68.5, 2883, 3386),
}
BURIED_LABELS = {
    "dob0_wet": "DOB 0, wet",
    "dob50_wet": "DOB 50, wet",
    "dob50_dry": "DOB 50, dry",
    "dob150_wet": "DOB 150, wet",
}


def _packing_of(case: Path) -> Path:
    import tomllib

    d = tomllib.loads(case.read_text())["dem"]
    return case.parent / d["packing"]


def _trends(r: dict) -> list:
    """The trends of docs/validation/buried-charge.md section 6 (D-1 and D-4) as
    (statement, holds) over the cases run."""
    out = []

    def have(*k):
        return all(x in r for x in k)

    if have("dob0_wet", "dob50_wet", "dob150_wet"):
        for q, name in [("max_mm", "delta_max"), ("res_mm", "delta_res")]:
            out.append((f"{name}(50 wet) > {name}(0 wet) and > {name}(150 wet)",
                        r["dob50_wet"][q] > r["dob0_wet"][q]
                        and r["dob50_wet"][q] > r["dob150_wet"][q]))
        out.append(("I(0 wet) < I(50 wet) < I(150 wet)",
                    r["dob0_wet"]["impulse_Ns"] < r["dob50_wet"]["impulse_Ns"]
                    < r["dob150_wet"]["impulse_Ns"]))
    if have("dob50_wet", "dob50_dry"):
        out.append(("delta_max(50 wet) > delta_max(50 dry)",
                    r["dob50_wet"]["max_mm"] > r["dob50_dry"]["max_mm"]))
        out.append(("I(50 wet) > I(50 dry) (D-4, diagnostic)",
                    r["dob50_wet"]["impulse_Ns"] > r["dob50_dry"]["impulse_Ns"]))
    return out


def buried(out: Path, cases: Sequence[str], threads: Optional[int], sets: Sequence[str],
           resolution: Optional[float] = None, reuse: bool = False,
           examples: Optional[Path] = None) -> Path:
    from . import _engine

    decks = None
    if not (reuse and all((out / c / "summary.json").exists() for c in cases)):
        # found before the first run, so that a missing deck stops the report at once
        decks = examples_dir(examples, f"{BURIED_DIR}/{cases[0]}.toml") / BURIED_DIR
        missing = [c for c in cases if not (decks / f"{c}.toml").exists()]
        if missing:
            raise DecksNotFound(f"no {', '.join(missing)} deck in {decks}")
    out.mkdir(parents=True, exist_ok=True)
    rows, results, by_case = [], [], {}
    for name in cases:
        d = out / name
        t0 = time.time()
        if reuse and (d / "summary.json").exists():
            res = read_results(d)
            wall = res.summary["wall_time_s"]
        else:
            case = decks / f"{name}.toml"
            packing = _packing_of(case)
            if not packing.exists():
                print(f"{name}: packing {packing.name} missing, packing it (brisance pack)",
                      flush=True)
                args = ["brisance", "pack", str(case)]
                if threads:
                    args += ["--threads", str(threads)]
                if _engine().main(args) != 0:
                    raise RuntimeError(f"brisance pack {case} failed")
            res = run(str(case), out=str(d), resolution=resolution,
                      set=["output.vtk=false", *sets], threads=threads, force=True)
            wall = time.time() - t0
        s = res.summary
        results.append(res)
        mt, mn, rt, rn, it, inum = TABLE6[name]
        row = {
            "case": name,
            "max_mm": s["center_max_deflection_m"] * 1e3,
            "res_mm": s["center_residual_deflection_m"] * 1e3,
            # quarter model: the whole plate takes four times the quarter's impulse
            "impulse_Ns": 4 * s["plate_impulse_Ns"],
            "impulse_gas_Ns": 4 * s["plate_impulse_gas_Ns"],
            "impulse_dem_Ns": 4 * s["plate_impulse_dem_Ns"],
            "test": {"max_mm": mt, "res_mm": rt, "impulse_Ns": it},
            "paper": {"max_mm": mn, "res_mm": rn, "impulse_Ns": inum},
            "spheres": 4 * s["dem"]["spheres"],
            "explosive_particles": 4 * s["explosive_particles"],
            "rung_down": s["rung_down"],
            "ledger": s["energy_drift"],
            "commit": s.get("brisance_commit"),
            "packing_fnv1a": s["dem"].get("packing_fnv1a", "not recorded"),
            "wall_s": wall,
            "threads": s["threads"],
            "dem_s": s["timing_s"].get("dem"),
        }
        for q in ("max_mm", "res_mm", "impulse_Ns"):
            row[f"error_{q}_pct"] = 100 * (row[q] / row["test"][q] - 1)
        rows.append(row)
        by_case[name] = row
        print(f"{name}: delta_max {row['max_mm']:.1f} mm (test {mt}), impulse "
              f"{row['impulse_Ns']:.0f} N s (test {it}), wall {wall:.0f} s", flush=True)
    plot_plate(results, [BURIED_LABELS[c] for c in cases], out / "plate.png",
               title="0.75 kg m/46 in sand, 8 mm Weldox 700E (quarter model)")
    (out / "report.json").write_text(json.dumps(rows, indent=1) + "\n")
    engines = _engines([r.summary for r in results], list(cases))
    r0 = rows[0]
    # each depth has its own packing: a range where their sphere counts differ
    counts = sorted({r["spheres"] for r in rows})
    spheres = (f"{counts[0]:,}" if len(counts) == 1
               else f"{counts[0]:,} to {counts[-1]:,}")
    band = {"max_mm": 10, "res_mm": 20, "impulse_Ns": 20}
    lines = [
        "# Buried charge under a Weldox 700E plate (Teng 2016, Table 6)",
        "",
        f"brisance {s['brisance_version']} ({engines}), `python -m brisance.report buried`:"
        f" {r0['explosive_particles']:,} explosive particles and {spheres} sand spheres"
        f" in the whole model (a quarter is run). One"
        " model for all four cases: only the depth (and its packing) or the sand changes."
        " Case and parameters: docs/validation/buried-charge.md.",
        "",
        "| case | δmax test / paper (mm) | δmax brisance | error | δres test / paper (mm) |"
        " δres brisance | error | impulse test / paper (N s) | impulse brisance (gas + sand)"
        " | error | ledger | wall (s), threads |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def err(r, q):
        e = r[f"error_{q}_pct"]
        mark = "" if abs(e) <= band[q] else " **out**"
        return f"{e:+.1f}%{mark}"

    for r in rows:
        t, p = r["test"], r["paper"]
        lines.append(
            f"| {BURIED_LABELS[r['case']]} | {t['max_mm']} / {p['max_mm']} | {r['max_mm']:.1f} | "
            f"{err(r, 'max_mm')} | {t['res_mm']} / {p['res_mm']} | {r['res_mm']:.1f} | "
            f"{err(r, 'res_mm')} | {t['impulse_Ns']} / {p['impulse_Ns']} | "
            f"{r['impulse_Ns']:.0f} ({r['impulse_gas_Ns']:.0f} + {r['impulse_dem_Ns']:.0f}) | "
            f"{err(r, 'impulse_Ns')} | {r['ledger']:.1e} | {r['wall_s']:.0f}, {r['threads']} |")
    lines += [
        "",
        "Bands (docs/validation/buried-charge.md section 6, D-3): δmax ±10%, impulse ±20%;"
        " δres ±20% reported. δmax is the"
        " largest centre deflection up to the end of the particle phase (10 ms); δres the"
        " centre after the ring-down with the loads removed; the impulse the plate's up to"
        " 10 ms, the corners it is held by included (decision D31; the holder's own load is not"
        " modelled).",
        "",
        "Packings, by the FNV-1a fingerprint of each file (`summary.json`,"
        " `dem.packing_fnv1a`; `brisance pack` makes the same file for the same case and"
        " engine): " + ", ".join(f"{BURIED_LABELS[r['case']]} `{r['packing_fnv1a']}`"
                                  for r in rows) + ".",
        "",
        "Trends (docs/validation/buried-charge.md section 6, D-1, D-4):",
        "",
    ]
    for text, holds in _trends(by_case):
        lines.append(f"- {text}: {'holds' if holds else '**does not hold**'}")
    lines += ["", "![deflection and impulse](plate.png)", ""]
    md = out / "report.md"
    md.write_text("\n".join(lines))
    return md


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m brisance.report",
                                 description="Validation reports of brisance.")
    ap.add_argument("which", choices=["airblast", "buried"])
    ap.add_argument("--resolution", type=float,
                    help="particle count factor (airblast, default 1: 50k explosive / 425k air,"
                         " the paper's converged; buried: of the cases' own counts)")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--standoffs", type=int, nargs="+", default=[150, 200, 250],
                    choices=[150, 200, 250])
    ap.add_argument("--threads", type=int)
    ap.add_argument("--set", action="append", default=[], help="extra KEY=VALUE overrides")
    ap.add_argument("--cases", nargs="+", default=list(TABLE6), choices=list(TABLE6),
                    help="buried: the cases to run")
    ap.add_argument("--reuse", action="store_true",
                    help="report the runs already in OUT (with a summary.json)")
    ap.add_argument("--examples", type=Path, metavar="DIR",
                    help="the examples/ folder of a brisance checkout, which holds the decks"
                         f" ({AIRBLAST_DECK}, {BURIED_DIR}/); default: this checkout's when"
                         " the package runs from one, else ./examples. The buried cases"
                         " write their packings there")
    a = ap.parse_args(argv)
    try:
        if a.which == "airblast":
            md = airblast(a.resolution or 1.0, a.out, a.standoffs, a.threads, a.set, a.reuse,
                          a.examples)
        else:
            md = buried(a.out, a.cases, a.threads, a.set, a.resolution, a.reuse, a.examples)
    except DecksNotFound as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
