"""Figures of brisance runs: energy and shock-front histories of several runs.

    python -m brisance.plots energy results/pbm results/cpm --labels PBM CPM --out energy.png
    python -m brisance.plots front results/free_air --out front.png
    python -m brisance.plots plate results/airblast_150 results/airblast_200 --out plate.png

Drawn with matplotlib's Agg canvas (no display needed; pyplot's backend is left alone).
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Optional, Sequence, Union

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import Result, read_results

RunLike = Union[str, "os.PathLike[str]", Result]

__all__ = ["plot_energy", "plot_front", "plot_plate"]


def _load(runs: Union[RunLike, Sequence[RunLike]]) -> list:
    if isinstance(runs, (str, os.PathLike, Result)):
        runs = [runs]
    return [r if isinstance(r, Result) else read_results(r) for r in runs]


def _labels(results: list, labels: Optional[Sequence[str]]) -> list:
    if labels is None:
        return [r.label for r in results]
    labels = list(labels)
    if len(labels) != len(results):
        raise ValueError(f"{len(labels)} labels for {len(results)} runs")
    return labels


def _save(fig: Figure, out_png: Optional[Union[str, "os.PathLike[str]"]]) -> Figure:
    if out_png is not None:
        FigureCanvasAgg(fig)
        fig.savefig(os.fspath(out_png), dpi=150)
    return fig


def _finish(fig: Figure, ax, ylabel: str, title: str, out_png) -> Figure:
    ax.set_xlabel("time (µs)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return _save(fig, out_png)


def plot_energy(
    runs: Union[RunLike, Sequence[RunLike]],
    labels: Optional[Sequence[str]] = None,
    out_png: Optional[Union[str, "os.PathLike[str]"]] = None,
    title: Optional[str] = None,
) -> Figure:
    """Translational (solid) and total (dashed) gas energy against time in us, one colour
    per run; e.g. PBM against CPM in the closed vessel. Runs are results folders or
    Result objects. Saves a PNG when out_png is given; returns the Figure."""
    results = _load(runs)
    names = _labels(results, labels)
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot()
    for k, (r, name) in enumerate(zip(results, names)):
        e = r.energy
        if "time_s" not in e:
            raise ValueError(f"{name}: no energy history")
        t_us = e["time_s"] * 1e6
        c = f"C{k % 10}"
        ax.plot(t_us, e["translational_J"], color=c, lw=1.5, label=f"{name}: translational")
        ax.plot(t_us, e["total_J"], color=c, lw=1.0, ls="--", label=f"{name}: total")
    return _finish(fig, ax, "gas energy (J)", title or "Gas energy", out_png)


def plot_front(
    runs: Union[RunLike, Sequence[RunLike]],
    labels: Optional[Sequence[str]] = None,
    out_png: Optional[Union[str, "os.PathLike[str]"]] = None,
    title: Optional[str] = None,
) -> Figure:
    """Shock-front radius against time in us, one line per run (runs need a [front]
    tracker). Saves a PNG when out_png is given; returns the Figure."""
    results = _load(runs)
    names = _labels(results, labels)
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot()
    for k, (r, name) in enumerate(zip(results, names)):
        f = r.front
        if "radius_m" not in f:
            raise ValueError(f"{name}: no front history (the case has no [front] table)")
        ax.plot(f["time_s"] * 1e6, f["radius_m"], color=f"C{k % 10}", lw=1.5, label=name)
    return _finish(fig, ax, "front radius (m)", title or "Shock front", out_png)


def plot_plate(
    runs: Union[RunLike, Sequence[RunLike]],
    labels: Optional[Sequence[str]] = None,
    out_png: Optional[Union[str, "os.PathLike[str]"]] = None,
    title: Optional[str] = None,
    part: Optional[str] = None,
) -> Figure:
    """Centre deflection (mm) and accumulated impulse (N s) of a shell part against time
    (ms), one line per run, in two panels; with sand, the gas's and the sand's impulse
    as thinner lines beside the total. `part` defaults to
    the first shell of each run. Saves a PNG when out_png is given; returns the Figure."""
    results = _load(runs)
    names = _labels(results, labels)
    sand = False
    fig = Figure(figsize=(7.0, 7.0))
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    for k, (r, name) in enumerate(zip(results, names)):
        n = r.nodes
        cols = [c for c in n if c.endswith("_deflection_m")]
        if not cols:
            raise ValueError(f"{name}: no shell history (nodes.csv)")
        p = part or cols[0][: -len("_deflection_m")]
        t = n["time_s"] * 1e3
        ax1.plot(t, n[f"{p}_deflection_m"] * 1e3, color=f"C{k % 10}", lw=1.5, label=name)
        def norm(prefix: str):
            return sum(n[f"{prefix}_{a}_Ns"] ** 2 for a in "xyz") ** 0.5

        gas = norm(f"{p}_impulse")
        if f"{p}_dem_impulse_x_Ns" in n:
            # with sand: the total (the vector sum) solid, the gas's and the sand's dashed
            total = sum((n[f"{p}_impulse_{a}_Ns"] + n[f"{p}_dem_impulse_{a}_Ns"]) ** 2
                        for a in "xyz") ** 0.5
            ax2.plot(t, total, color=f"C{k % 10}", lw=1.5, label=name)
            ax2.plot(t, gas, color=f"C{k % 10}", lw=0.8, ls="--")
            ax2.plot(t, norm(f"{p}_dem_impulse"), color=f"C{k % 10}", lw=0.8, ls=":")
            sand = True
        else:
            ax2.plot(t, gas, color=f"C{k % 10}", lw=1.5, label=name)
    ax1.set_ylabel("centre deflection (mm)")
    ax1.grid(True, alpha=0.3)
    ax1.legend()
    ax1.set_title(title or "Plate response")
    ax2.set_ylabel("impulse on the part (N s): total; gas --, sand :" if sand
                   else "gas impulse on the part (N s)")
    ax2.set_xlabel("time (ms)")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(fig, out_png)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m brisance.plots", description="Plot histories of brisance runs."
    )
    ap.add_argument("what", choices=["energy", "front", "plate"], help="which history")
    ap.add_argument("dirs", nargs="+", metavar="DIR", help="results folders")
    ap.add_argument("--labels", nargs="+", help="one label per folder")
    ap.add_argument("--title")
    ap.add_argument("--out", required=True, help="PNG file to write")
    a = ap.parse_args(argv)
    plot = {"energy": plot_energy, "front": plot_front, "plate": plot_plate}[a.what]
    try:
        plot(a.dirs, a.labels, a.out, title=a.title)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
