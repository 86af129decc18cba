"""Partitioned snapshots of a run on several MPI ranks (docs/parallel.md), opened with VTK's
own reader for them (vtkXMLPPolyDataReader): the pieces of every rank hold together the
particles of the run on one process, field by field.

It needs the MPI build and Open MPI's mpirun: scripts/test.sh builds the one and provides the
other, and sets BRISANCE_MPI_BIN to the binary; without it the test is skipped, and says so."""
import os
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPPolyDataReader

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
MPI_BIN = os.environ.get("BRISANCE_MPI_BIN")
CASE = os.path.join(ROOT, "examples", "closed_vessel_tnt.toml")
OPTIONS = ["--quiet", "--threads", "1", "--set", "run.end_time=20e-6",
           "--set", "charges.0.n_particles=20000"]


def run(command, out):
    res = subprocess.run(command + ["run", CASE, "--out", str(out)] + OPTIONS,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def fields(reader_class, path):
    """Every point array of the file, and the points, as numpy arrays ordered by id."""
    reader = reader_class()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    poly = reader.GetOutput()
    pd = poly.GetPointData()
    out = {pd.GetArrayName(k): vtk_to_numpy(pd.GetArray(k)) for k in range(pd.GetNumberOfArrays())}
    out["points"] = vtk_to_numpy(poly.GetPoints().GetData())
    order = np.argsort(out["id"], kind="stable")
    return {k: v[order] for k, v in out.items()}


@pytest.mark.skipif(MPI_BIN is None, reason="BRISANCE_MPI_BIN not set: scripts/test.sh sets it")
def test_partitioned_snapshots_hold_the_single_process_particles(tmp_path):
    one, three = tmp_path / "one", tmp_path / "three"
    run([os.path.join(ROOT, "target", "release", "brisance")], one)
    run(["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", "3", MPI_BIN], three)
    series = ET.parse(three / "particles.pvd").getroot().findall("./Collection/DataSet")
    single = ET.parse(one / "particles.pvd").getroot().findall("./Collection/DataSet")
    assert len(series) == len(single) >= 2
    for mine, theirs in zip(series, single):
        assert mine.get("timestep") == theirs.get("timestep")
        assert mine.get("file").endswith(".pvtp")
        parts = fields(vtkXMLPPolyDataReader, three / mine.get("file"))
        whole = fields(vtkXMLPolyDataReader, one / theirs.get("file"))
        assert len(parts["id"]) > 20000
        assert set(parts) == set(whole)
        for name, values in whole.items():
            assert np.array_equal(parts[name], values), name
