"""The buried-charge report on a small sand run: its table (errors against Table 6), the
plate histories with the sand's impulse apart, and the trends over the cases present."""

import json
import re

import pytest

import brisance
from brisance import report

SAND_CASE = """
[run]
end_time = "5 ms"
particle_end_time = "3 ms"
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.1]
[[charges]]
explosive = "M46"
geometry = { shape = "sphere", center = [0, 0, 0.002], radius = "4 mm" }
n_particles = 1000
[[shells]]
name = "plate"
thickness = "2 mm"
material = { model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0.03, min = [-0.04, -0.04], max = [0.04, 0.04], elements = [8, 8] }
points = [{ name = "center", position = [0, 0, 0.03] }]
[[shells.constraints]]
region = { shape = "box", min = [-0.05, -0.05, 0.02], max = [-0.039, 0.05, 0.04] }
fix = "clamped"
[dem]
preset = "sand_dry"
packing = "pile.csv"
soil = { min = [-0.02, -0.02, 0.007], max = [0.02, 0.02, 0.024] }
# light sand, so that it reaches the plate in a short run
bulk_density = 300
radius = "4 mm"
box_walls = false
[output]
history_interval = "0.05 ms"
vtk = false
"""


def test_buried_report_of_a_small_sand_run(tmp_path):
    r = 4e-3
    rows = ["x_m,y_m,z_m,radius_m"]
    for k in range(16):
        i, j = k % 4, k // 4
        rows.append(f"{-0.0123 + 2.05 * r * i:e},{-0.0123 + 2.05 * r * j:e},{0.012:e},{r:e}")
    (tmp_path / "pile.csv").write_text("\n".join(rows) + "\n")
    case = tmp_path / "sand.toml"
    case.write_text(SAND_CASE)
    res = brisance.run(case, out=tmp_path / "dob50_wet", threads=1)
    s = res.summary
    # the sand reached the plate and is counted apart from the gas
    assert s["plate_impulse_dem_Ns"] > 0 and s["plate_impulse_gas_Ns"] > 0
    assert "plate_dem_impulse_z_Ns" in res.nodes
    md = report.buried(tmp_path, ["dob50_wet"], threads=1, sets=[], reuse=True)
    rows = json.loads((tmp_path / "report.json").read_text())
    assert len(rows) == 1
    row = rows[0]
    assert row["impulse_Ns"] == pytest.approx(4 * s["plate_impulse_Ns"], rel=1e-12)
    assert row["error_impulse_Ns_pct"] == pytest.approx(100 * (row["impulse_Ns"] / 2623 - 1))
    assert row["max_mm"] == pytest.approx(s["center_max_deflection_m"] * 1e3)
    text = md.read_text()
    assert "| DOB 50, wet | 102.5 / 102.0 |" in text
    # the run names the engine that made it, and the report repeats it
    assert re.fullmatch(r"[0-9a-f]{7,}(-modified)?|unknown", s["brisance_commit"])
    assert f"engine commit {s['brisance_commit']}" in text
    assert (tmp_path / "plate.png").stat().st_size > 10_000


def test_trends_of_table6():
    r = {
        "dob0_wet": {"max_mm": 90, "res_mm": 80, "impulse_Ns": 2000},
        "dob50_wet": {"max_mm": 100, "res_mm": 90, "impulse_Ns": 2600},
        "dob50_dry": {"max_mm": 95, "res_mm": 85, "impulse_Ns": 2700},
        "dob150_wet": {"max_mm": 70, "res_mm": 60, "impulse_Ns": 2500},
    }
    t = dict(report._trends(r))
    assert t["delta_max(50 wet) > delta_max(0 wet) and > delta_max(150 wet)"]
    assert not t["I(0 wet) < I(50 wet) < I(150 wet)"]
    assert t["delta_max(50 wet) > delta_max(50 dry)"]
    assert not t["I(50 wet) > I(50 dry) (D-4, diagnostic)"]


def test_engines_of_runs_made_by_different_commits():
    one = report._engines([{"brisance_commit": "abc1234"}] * 2, ["a", "b"])
    assert one == "engine commit abc1234"
    mixed = report._engines([{"brisance_commit": "abc1234"}, {}, {"brisance_commit": "abc1234"}],
                            ["a", "b", "c"])
    assert mixed == "engine commits abc1234 (a, c); not recorded (b)"
