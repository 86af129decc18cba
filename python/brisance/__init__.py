"""brisance: particle blast simulation (CPM and PBM gas particles) from Python.

    import brisance
    r = brisance.run("examples/closed_vessel_tnt.toml", out="results/a2",
                     set=["gas.model=cpm"])
    r.energy["time_s"], r.energy["translational_J"], r.summary["energy_drift"]

    r = brisance.read_results("results/a2")   # the same from a results folder

A case is a TOML file or a dict of the same tables ({"run": {...}, "domain": {...}}).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Union

import numpy as np

__all__ = ["run", "resume", "read_results", "Result", "__version__"]

__version__ = "0.1.0"

PathLike = Union[str, "os.PathLike[str]"]


# The keys of a run's dict that are not the parts' history files.
_RUN_KEYS = {"energy", "sensors", "front", "summary", "resolved_case", "dir"}


class Result:
    """One run's histories: energy, sensors, front and the parts' files in `parts` by file
    stem (`nodes`: shell points, also as `nodes`; column name -> 1-D float64 array, time in
    s in "time_s"), the summary dict, and the resolved case (TOML text)."""

    def __init__(
        self,
        energy: Dict[str, np.ndarray],
        sensors: Dict[str, np.ndarray],
        front: Dict[str, np.ndarray],
        summary: Dict[str, Any],
        resolved_case: Optional[str] = None,
        dir: Optional[str] = None,
        nodes: Optional[Dict[str, np.ndarray]] = None,
        parts: Optional[Dict[str, Dict[str, np.ndarray]]] = None,
    ):
        self.parts = dict(parts or {})
        if nodes is not None:
            self.parts["nodes"] = nodes
        self.nodes = self.parts.get("nodes", {})
        self.energy = energy
        self.sensors = sensors
        self.front = front
        self.summary = summary
        self.resolved_case = resolved_case
        self.dir = dir

    @classmethod
    def _from_dict(cls, d: Mapping[str, Any]) -> "Result":
        return cls(
            energy=dict(d["energy"]),
            sensors=dict(d["sensors"]),
            front=dict(d["front"]),
            summary=dict(d["summary"]),
            resolved_case=d.get("resolved_case"),
            dir=d.get("dir"),
            parts={k: dict(v) for k, v in d.items() if k not in _RUN_KEYS},
        )

    @property
    def label(self) -> str:
        """A short name for plots: the title and exchange model."""
        title = self.summary.get("title") or (Path(self.dir).name if self.dir else "run")
        model = self.summary.get("model")
        return f"{title} ({model})" if model else str(title)

    def __repr__(self) -> str:
        s = self.summary
        rows = len(next(iter(self.energy.values()), ()))
        parts = []
        if s.get("title"):
            parts.append(f"title={s['title']!r}")
        if s.get("model"):
            parts.append(f"model={s['model']!r}")
        if "end_time_s" in s:
            parts.append(f"end_time_s={s['end_time_s']:.4g}")
        if "steps" in s:
            parts.append(f"steps={s['steps']}")
        if "particles_final" in s:
            parts.append(f"particles={s['particles_final']}")
        if "energy_drift" in s:
            parts.append(f"energy_drift={s['energy_drift']:.2e}")
        parts.append(f"history_rows={rows}")
        parts.append(f"sensors={_sensor_names(self.sensors)}")
        if self.front:
            parts.append("front=yes")
        if self.dir:
            parts.append(f"dir={self.dir!r}")
        return "Result(" + ", ".join(parts) + ")"


def _sensor_names(cols: Mapping[str, Any]) -> list:
    return [c[: -len("_pressure_Pa")] for c in cols if c.endswith("_pressure_Pa")]


def _json_default(o: Any) -> Any:
    # numpy scalars and arrays, paths
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, os.PathLike):
        return os.fspath(o)
    raise TypeError(f"{type(o).__name__} is not allowed in a case dict")


def _engine():
    from . import _brisance

    return _brisance


def run(
    case: Union[PathLike, Mapping[str, Any]],
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    set: Optional[Iterable[str]] = None,
    resolution: Optional[float] = None,
    force: bool = False,
    checkpoint_every: Optional[float] = None,
) -> Result:
    """Run a case to its end time.

    case: a case file path, or a dict of the case tables (values in SI units, or strings
        with units as in a case file, e.g. "10 mm").
    out: results folder to write (case.resolved.toml, energy.csv, sensors.csv, front.csv,
        summary.json, VTK snapshots); no files are written when None.
    threads: worker threads (default: all cores).
    set: overrides "KEY=VALUE" by dotted path, e.g. ["gas.model=cpm"].
    resolution: multiplies every gas particle count.
    force: write into a results folder that is not empty.
    checkpoint_every: write checkpoint.bin into `out` every this many simulated seconds.

    A bad case raises ValueError naming the key and the allowed range.
    """
    if isinstance(case, Mapping):
        try:
            text = json.dumps(case, allow_nan=False, default=_json_default)
        except (TypeError, ValueError) as e:
            raise ValueError(f"<dict>: {e}") from None
        kw = dict(case_path=None, case_json=text)
    elif isinstance(case, (str, os.PathLike)):
        kw = dict(case_path=os.fspath(case), case_json=None)
    else:
        raise TypeError("case must be a path or a dict")
    if isinstance(set, str):
        set = [set]
    d = _engine().run(
        out=None if out is None else os.fspath(out),
        threads=threads,
        set=list(set or []),
        resolution=resolution,
        force=force,
        checkpoint_every=checkpoint_every,
        **kw,
    )
    return Result._from_dict(d)


def resume(
    dir: PathLike, threads: Optional[int] = None, checkpoint_every: Optional[float] = None
) -> Result:
    """Continue a run from the checkpoint.bin in its results folder, to the end time."""
    d = _engine().resume(os.fspath(dir), threads=threads, checkpoint_every=checkpoint_every)
    return Result._from_dict(d)


def _read_csv(path: Path) -> Dict[str, np.ndarray]:
    if not path.exists():
        return {}
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip()
        if not header:
            return {}
        names = header.split(",")
        lines = [ln for ln in f if ln.strip()]
    if lines:
        data = np.loadtxt(lines, delimiter=",", dtype=np.float64, ndmin=2)
    else:
        data = np.empty((0, len(names)))
    return {n: np.ascontiguousarray(data[:, j]) for j, n in enumerate(names)}


def read_results(dir: PathLike) -> Result:
    """Load a results folder (energy.csv, sensors.csv, front.csv, the parts' files such as
    nodes.csv, summary.json) with numpy; the engine is not needed. Files not there come back
    empty."""
    p = Path(dir)
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: no such results folder")
    summary: Dict[str, Any] = {}
    if (p / "summary.json").exists():
        summary = json.loads((p / "summary.json").read_text(encoding="utf-8"))
    resolved = None
    if (p / "case.resolved.toml").exists():
        resolved = (p / "case.resolved.toml").read_text(encoding="utf-8")
    return Result(
        energy=_read_csv(p / "energy.csv"),
        sensors=_read_csv(p / "sensors.csv"),
        front=_read_csv(p / "front.csv"),
        summary=summary,
        resolved_case=resolved,
        dir=str(p),
        nodes=_read_csv(p / "nodes.csv"),
        parts={
            f.stem: _read_csv(f)
            for f in sorted(p.glob("*.csv"))
            if f.stem not in _RUN_KEYS
        },
    )
