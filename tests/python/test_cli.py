"""`pip install` puts a `brisance` command next to the interpreter: the same command line
as the Rust binary."""

import os
import subprocess
import sys


def _command():
    exe = os.path.join(os.path.dirname(sys.executable), "brisance")
    assert os.path.exists(exe), f"no brisance command installed next to {sys.executable}"
    return exe


def test_installed_command_runs_the_command_line(tmp_path):
    out = subprocess.run([_command(), "info"], capture_output=True, text=True, check=True)
    assert "explosive presets" in out.stdout and "C4" in out.stdout
    case = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "closed_vessel_tnt.toml")
    res = subprocess.run(
        [_command(), "run", case, "--out", str(tmp_path / "r"), "--quiet",
         "--set", "charges.0.n_particles=2000", "--set", "run.end_time=5e-6",
         "--set", "output.vtk=false"],
        capture_output=True, text=True,
    )
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "r" / "summary.json").exists()
    bad = subprocess.run([_command(), "run", "no-such-case.toml", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "no-such-case.toml" in bad.stderr
