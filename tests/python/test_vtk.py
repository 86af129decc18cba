"""Snapshots read back with a real VTK reader (meshio), matching the run's own state."""
import glob
import os
import xml.etree.ElementTree as ET

import meshio
import numpy as np

import brisance

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_snapshots_read_with_meshio(tmp_path):
    out = tmp_path / "vessel"
    r = brisance.run(
        os.path.join(ROOT, "examples", "closed_vessel_tnt.toml"),
        out=str(out),
        set=["charges.0.n_particles=2000", "run.end_time=20e-6", "output.snapshot_interval=10e-6"],
    )
    series = ET.parse(out / "particles.pvd").getroot()
    entries = series.findall("./Collection/DataSet")
    assert [float(e.get("timestep")) for e in entries] == [0.0, 1e-5, 2e-5]
    last = meshio.read(out / entries[-1].get("file"))
    n_he = int(r.summary["explosive_particles"])
    n_air = int(r.summary["air_particles"])
    assert last.points.shape == (n_he + n_air, 3)
    assert {"velocity", "translational_energy", "spin_energy", "species", "id", "active"} <= set(last.point_data)
    # every particle active at 20 us (the burn ends at 1.44 us), ids unique
    assert np.all(last.point_data["active"] == 1)
    assert len(np.unique(last.point_data["id"])) == n_he + n_air
    # the snapshot's energies add up to the energy history at the same time
    total = last.point_data["translational_energy"].sum() + last.point_data["spin_energy"].sum()
    assert abs(total / r.energy["total_J"][-1] - 1.0) < 1e-9
    # all particles inside the vessel
    assert np.all(np.linalg.norm(last.points, axis=1) <= 0.040 + 1e-12)
    assert len(glob.glob(str(out / "snapshots" / "*.vtu"))) == 3
