"""Snapshots read back with VTK's own XML reader (the `vtk` package), matching the run's
histories and summary. The .pvd series is read as XML (plain vtk has no reader for it) and
each file it names is opened with vtkXMLPolyDataReader."""
import glob
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

import brisance

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
FIELDS = {"velocity", "translational_energy", "spin_energy", "species", "id", "active"}
# Float32 values summed in float64: each value is rounded by at most 6e-8 of itself
FLOAT32_SUM = 1e-6


@pytest.fixture(scope="module")
def vtk_messages():
    """VTK's warnings and errors, which it prints instead of raising."""
    window = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(window)
    yield window
    vtkOutputWindow.SetInstance(None)


def read_series(out, messages):
    """(time, snapshot as a dict of numpy arrays) for every file of particles.pvd."""
    series = ET.parse(out / "particles.pvd").getroot()
    snaps = []
    for entry in series.findall("./Collection/DataSet"):
        path = out / entry.get("file")
        assert path.suffix == ".vtp"
        reader = vtkXMLPolyDataReader()
        reader.SetFileName(str(path))
        reader.Update()
        assert reader.GetErrorCode() == 0, path
        assert messages.GetOutput() == "", messages.GetOutput()
        poly = reader.GetOutput()
        n = poly.GetNumberOfPoints()
        assert poly.GetNumberOfVerts() == n and poly.GetNumberOfCells() == n
        pd = poly.GetPointData()
        snap = {pd.GetArrayName(k): vtk_to_numpy(pd.GetArray(k)) for k in range(pd.GetNumberOfArrays())}
        snap["points"] = vtk_to_numpy(poly.GetPoints().GetData()) if n else np.zeros((0, 3))
        snap["time"] = vtk_to_numpy(poly.GetFieldData().GetArray("TimeValue"))[0]
        assert snap["time"] == pytest.approx(float(entry.get("timestep")), rel=1e-9, abs=1e-15)
        assert FIELDS <= set(snap), set(snap)
        assert snap["velocity"].shape == (n, 3)
        snaps.append((float(entry.get("timestep")), snap))
    return snaps


def history_row(r, t):
    """Index of the energy.csv row at time t."""
    k = int(np.argmin(np.abs(r.energy["time_s"] - t)))
    assert abs(r.energy["time_s"][k] - t) <= 1e-12, (t, r.energy["time_s"][k])
    return k


def check_energies(r, t, snap):
    k = history_row(r, t)
    for field, column in [("translational_energy", "translational_J"), ("spin_energy", "spin_J")]:
        total = snap[field].astype(np.float64).sum()
        assert total == pytest.approx(r.energy[column][k], rel=FLOAT32_SUM), (t, field)
    # particles waiting for the burn front carry nothing yet
    waiting = snap["active"] == 0
    assert np.all(snap["translational_energy"][waiting] == 0)
    assert np.all(snap["velocity"][waiting] == 0)


def test_closed_vessel_snapshots(tmp_path, vtk_messages):
    out = tmp_path / "vessel"
    r = brisance.run(
        os.path.join(ROOT, "examples", "closed_vessel_tnt.toml"),
        out=str(out),
        set=["charges.0.n_particles=2000", "run.end_time=20e-6", "output.snapshot_interval=10e-6"],
    )
    snaps = read_series(out, vtk_messages)
    assert [t for t, _ in snaps] == [0.0, 1e-5, 2e-5]
    assert len(glob.glob(str(out / "snapshots" / "*.vtp"))) == 3
    n_he = int(r.summary["explosive_particles"])
    n_air = int(r.summary["air_particles"])
    for t, snap in snaps:
        # nothing leaves a closed vessel: every particle is in every snapshot, once
        assert snap["points"].shape == (n_he + n_air, 3)
        assert len(np.unique(snap["id"])) == n_he + n_air
        assert np.all(np.linalg.norm(snap["points"], axis=1) <= 0.040 * (1 + 1e-6))
        check_energies(r, t, snap)
    # at t = 0 the charge is still waiting for the burn front (air only is active); the burn
    # ends at 1.44 us, so everything is active at 10 and 20 us
    first, last = snaps[0][1], snaps[-1][1]
    assert np.sum(first["active"]) == n_air
    assert np.all(last["active"] == 1)
    assert len(last["active"]) == int(r.summary["particles_final"])
    species = set(np.unique(last["species"]).tolist())
    assert species == {0, 1}
    # the species index follows the energy history's species columns
    he = last["species"] == 0
    k = history_row(r, 2e-5)
    assert last["translational_energy"][he].astype(np.float64).sum() == pytest.approx(
        r.energy["tnt_translational_J"][k], rel=FLOAT32_SUM
    )


def test_free_air_snapshots_count_active_and_waiting(tmp_path, vtk_messages):
    """Free faces remove particles and the 15 kg charge burns for 19 us: a snapshot at 10 us
    holds the active particles and those still waiting, and at 25 us the survivors."""
    out = tmp_path / "free"
    r = brisance.run(
        os.path.join(ROOT, "examples", "free_air_tnt_15kg.toml"),
        out=str(out),
        set=[
            "charges.0.n_particles=2000",
            "run.end_time=25e-6",
            "output.snapshot_interval=10e-6",
            "output.snapshot_times=[25e-6]",
            "output.history_interval=5e-6",
        ],
    )
    snaps = read_series(out, vtk_messages)
    assert [t for t, _ in snaps] == [0.0, 1e-5, 2e-5, 2.5e-5]
    n_he = int(r.summary["explosive_particles"])
    n_air = int(r.summary["air_particles"])
    mid = snaps[1][1]
    waiting = int(np.sum(mid["active"] == 0))
    assert 0 < waiting < n_he
    assert np.all(mid["species"][mid["active"] == 0] == 0)
    assert len(mid["points"]) <= n_he + n_air
    last = snaps[-1][1]
    assert np.all(last["active"] == 1)
    assert len(last["points"]) == int(r.summary["particles_final"])
    assert len(last["points"]) == n_he + n_air - int(r.summary["particles_removed"])
    assert int(r.summary["particles_removed"]) > 0
    lo, hi = np.zeros(3), np.full(3, 2.0)
    for t, snap in snaps:
        assert np.all(snap["points"] >= lo) and np.all(snap["points"] <= hi * (1 + 1e-6))
        check_energies(r, t, snap)


def test_plate_snapshots_hold_the_mesh_and_its_fields(tmp_path, vtk_messages):
    """The air-blast example, small: each snapshot time lists the particles (part 0) and the
    plate (part 1); the plate file has one quad per element, the displacement at the nodes
    equal to nodes.csv's centre deflection, and the element fields."""
    out = tmp_path / "plate"
    r = brisance.run(
        os.path.join(ROOT, "examples", "airblast_al6xn_150mm.toml"),
        out=str(out),
        resolution=0.1,
        set=["shells.0.plate.elements=[10, 10]", "run.end_time=0.2e-3",
             "run.particle_end_time=0", "output.snapshot_times=[0.1e-3]"],
    )
    series = ET.parse(out / "particles.pvd").getroot().findall("./Collection/DataSet")
    plates = [e for e in series if e.get("part") == "1"]
    # with shells, snapshots are taken at the end of the first step reaching each time
    times = [float(e.get("timestep")) for e in plates]
    assert len(times) == 3 and times[0] == 0.0 and times[-1] == pytest.approx(2e-4)
    assert 1e-4 <= times[1] < 1e-4 + 5e-6
    assert len(series) == 2 * len(plates)
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(out / plates[-1].get("file")))
    reader.Update()
    assert reader.GetErrorCode() == 0 and vtk_messages.GetOutput() == ""
    poly = reader.GetOutput()
    elements = r.summary["shells"][0]["elements"]
    assert poly.GetNumberOfPolys() == elements
    assert poly.GetNumberOfPoints() == r.summary["shells"][0]["nodes"]
    cd = poly.GetCellData()
    names = {cd.GetArrayName(k) for k in range(cd.GetNumberOfArrays())}
    assert {"effective_plastic_strain", "temperature", "thickness"} <= names
    u = vtk_to_numpy(poly.GetPointData().GetArray("displacement"))
    w_max = float(np.abs(u[:, 2]).max())
    w_centre = r.nodes["plate_deflection_m"][-1]
    assert w_centre > 0 and w_max == pytest.approx(w_centre, rel=1e-5)
    thick = vtk_to_numpy(cd.GetArray("thickness"))
    assert np.all(np.abs(thick / 3.4e-3 - 1) < 0.05)
