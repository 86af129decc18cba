"""Ctrl-C during brisance.run: the run stops after its step as the command line's SIGINT
stops it (histories flushed, a checkpoint, a summary marked not complete) and Python gets
KeyboardInterrupt; the checkpoint resumes to the end."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import brisance

ROOT = Path(__file__).resolve().parents[2]
FREE_AIR = ROOT / "examples" / "free_air_tnt_15kg.toml"
SMALL = ["run.end_time=0.4e-3", "output.vtk=false"]

# (SIGINT back to Python's handler first: a child started from a shell's background job
# inherits SIGINT ignored, and Python then installs no handler of its own)
SCRIPT = """
import signal, sys, brisance
signal.signal(signal.SIGINT, signal.default_int_handler)
try:
    brisance.run(sys.argv[1], out=sys.argv[2], set=sys.argv[3:], resolution=0.05, threads=1)
except KeyboardInterrupt:
    print("KeyboardInterrupt raised", flush=True)
    sys.exit(130)
print("run ended", flush=True)
"""


def test_ctrl_c_stops_the_run_with_a_checkpoint_and_raises_keyboard_interrupt(tmp_path):
    out = tmp_path / "cut"
    child = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(FREE_AIR), str(out), *SMALL],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    energy = out / "energy.csv"
    t0 = time.time()
    while not (energy.exists() and len(energy.read_text().splitlines()) >= 5):
        assert time.time() - t0 < 120, "the run wrote no history"
        assert child.poll() is None, child.communicate()
        time.sleep(0.02)
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=120)
    assert child.returncode == 130, (stdout, stderr)
    assert "KeyboardInterrupt raised" in stdout, (stdout, stderr)
    assert "PanicException" not in stderr, stderr
    assert (out / "checkpoint.bin").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    rows = len(energy.read_text().splitlines())
    r = brisance.resume(out, threads=1)
    assert r.summary["complete"] is True
    assert len(r.energy["time_s"]) > rows - 1
