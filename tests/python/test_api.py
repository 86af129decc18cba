"""The Python package: runs from a dict and from a case file, errors, results folders,
figures. Needs the extension built (`maturin develop --release`)."""

from pathlib import Path

import numpy as np
import pytest

import brisance
from brisance import plots

ROOT = Path(__file__).resolve().parents[2]
VESSEL = ROOT / "examples" / "closed_vessel_tnt.toml"
FACES = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"]


def air_box(**air):
    """Still air in a closed rigid 5 cm box, pressure read on the x_min face. 5,000 particles
    for 0.2 ms give about 5,000 hits on the face: shot noise of the mean pressure 1.5%."""
    return {
        "title": "closed air box",
        "run": {"end_time": 200e-6, "seed": 1},
        "domain": {
            "min": [0.0, 0.0, 0.0],
            "max": [0.05, 0.05, 0.05],
            "faces": {f: "reflect" for f in FACES},
        },
        "air": {"preset": "air", "n_particles": 5000, **air},
        "sensors": [{"name": "wall", "wall": "domain.x_min"}],
        "output": {"vtk": False},
    }


def test_closed_box_from_dict_conserves_energy_and_gives_wall_pressure():
    r = brisance.run(air_box(), threads=2)
    e = r.energy
    assert set(e) >= {"time_s", "translational_J", "spin_J", "total_J"}
    n = len(e["time_s"])
    assert n > 10
    assert all(len(v) == n and v.dtype == np.float64 for v in e.values())
    total = e["total_J"]
    assert np.all(np.abs(total - total[0]) <= 1e-9 * abs(total[0]))
    # air preset: e0 = 0.25 MJ/m^3, gamma = 1.4, so p = (gamma - 1) e0 = 0.1 MPa; the band is
    # four times the shot noise
    p = r.sensors["wall_pressure_Pa"][1:]
    assert len(p) == len(r.sensors["time_s"]) - 1
    assert abs(p.mean() - 1.0e5) < 0.06e5, p.mean()
    assert r.front == {}
    assert r.summary["air_particles"] == 5000
    assert r.summary["threads"] == 2
    assert r.dir is None
    assert "[domain]" in r.resolved_case
    assert "closed air box" in repr(r)


def test_bad_dict_raises_value_error_naming_key_and_range():
    with pytest.raises(ValueError) as e:
        brisance.run(air_box(density=-1.2))
    msg = str(e.value)
    assert "air.density" in msg and "must be > 0" in msg, msg


def test_unknown_key_in_dict_is_named():
    case = air_box()
    case["run"]["end_tme"] = 1e-6
    with pytest.raises(ValueError, match="end_tme"):
        brisance.run(case)


def test_case_file_into_folder_matches_read_results(tmp_path):
    out = tmp_path / "a2"
    r = brisance.run(
        VESSEL,
        out=out,
        threads=2,
        set=["charges.0.n_particles=4000", "run.end_time=20e-6", "output.vtk=false"],
    )
    assert r.dir == str(out)
    assert r.summary["explosive_particles"] == 4000
    back = brisance.read_results(out)
    for name in ("energy", "sensors", "front"):
        ours, theirs = getattr(r, name), getattr(back, name)
        assert list(ours) == list(theirs), name
        for col in ours:
            assert len(ours[col]) == len(theirs[col]), (name, col)
            np.testing.assert_allclose(ours[col], theirs[col], rtol=1e-8, atol=1e-300)
    assert len(r.energy["time_s"]) > 10
    assert back.summary["steps"] == r.summary["steps"]
    assert back.resolved_case is not None
    # results are never overwritten silently
    with pytest.raises(OSError, match="not empty"):
        brisance.run(VESSEL, out=out, set=["run.end_time=1e-6"])


def test_bad_case_file_names_file_line_and_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(VESSEL.read_text().replace("density = 1.275", "density = -1.275"))
    with pytest.raises(ValueError) as e:
        brisance.run(p)
    msg = str(e.value)
    assert "bad.toml:" in msg and "air.density" in msg and "must be > 0" in msg, msg


def test_checkpoint_and_resume(tmp_path):
    """Resumed from its last checkpoint (0.12 ms of 0.2 ms), a run repeats the rest bit for
    bit: the translational energy and the wall force depend on every collision and impact,
    so they would differ for any other trajectory (total energy would not: it is conserved)."""
    out = tmp_path / "box"
    full = brisance.run(air_box(), out=out, checkpoint_every=120e-6, threads=2)
    assert (out / "checkpoint.bin").exists()
    again = brisance.resume(out, threads=1)
    assert len(again.energy["time_s"]) == len(full.energy["time_s"])
    for key in ("translational_J", "spin_J"):
        np.testing.assert_array_equal(again.energy[key], full.energy[key])
    np.testing.assert_array_equal(again.sensors["wall_force_N"], full.sensors["wall_force_N"])
    # the histories do vary in time: equality is not of constants
    assert np.ptp(full.energy["translational_J"]) > 0 and np.ptp(full.sensors["wall_force_N"]) > 0


def test_plot_energy_writes_png(tmp_path):
    runs = [
        brisance.run(air_box(), set=[f"gas.model={m}"], threads=2) for m in ("pbm", "cpm")
    ]
    png = tmp_path / "energy.png"
    plots.plot_energy(runs, ["PBM", "CPM"], png)
    data = png.read_bytes()
    assert len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"


def test_plots_command_line(tmp_path):
    out = tmp_path / "box"
    brisance.run(air_box(), out=out)
    png = tmp_path / "cli.png"
    assert plots.main(["energy", str(out), "--labels", "box", "--out", str(png)]) == 0
    assert png.stat().st_size > 1000


def test_front_history_and_plot(tmp_path):
    out = tmp_path / "free_air"
    r = brisance.run(
        ROOT / "examples" / "free_air_tnt_15kg.toml",
        out=out,
        threads=2,
        set=[
            "charges.0.n_particles=400",
            "run.end_time=50e-6",
            "output.vtk=false",
            "output.snapshot_times=[]",
        ],
    )
    assert "radius_m" in r.front
    back = brisance.read_results(out)
    assert {k: len(v) for k, v in r.front.items()} == {k: len(v) for k, v in back.front.items()}
    png = tmp_path / "front.png"
    plots.plot_front([r], ["PBM"], png)
    assert png.stat().st_size > 1000
