"""Where the validation reports find their decks (decision D43): the checkout's examples/
from any working directory, `--examples DIR`, ./examples when the package is not in a
checkout (as after pip install), and a clear refusal before any run when none has them.
No simulation runs: the engine's run is replaced by one that records the deck it is given."""

import shutil
from pathlib import Path

import pytest

from brisance import report

ROOT = Path(__file__).resolve().parents[2]


class Ran(Exception):
    """Raised by the fake run, carrying the case it was given."""


def fake_run(case, **kwargs):
    raise Ran(Path(case))


def test_checkout_decks_found_from_another_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert report.examples_dir() == (ROOT / "examples").resolve()
    assert (report.examples_dir() / report.AIRBLAST_DECK).is_file()
    buried = report.examples_dir(deck=f"{report.BURIED_DIR}/dob50_wet.toml")
    assert (buried / report.BURIED_DIR / "dob0_wet.toml").is_file()


def test_airblast_runs_the_deck_it_is_pointed_at(tmp_path, monkeypatch):
    ex = tmp_path / "ex"
    ex.mkdir()
    shutil.copy(ROOT / "examples" / report.AIRBLAST_DECK, ex)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(report, "run", fake_run)
    with pytest.raises(Ran) as got:
        report.main(["airblast", "--out", str(tmp_path / "out"), "--examples", str(ex),
                     "--standoffs", "150"])
    assert got.value.args[0] == ex.resolve() / report.AIRBLAST_DECK


def test_without_a_checkout_the_working_directory_examples_are_used(tmp_path, monkeypatch):
    # as after pip install: no examples/ beside the package
    monkeypatch.setattr(report, "CHECKOUT_EXAMPLES", tmp_path / "site-packages" / "examples")
    shutil.copytree(ROOT / "examples" / report.BURIED_DIR, tmp_path / "examples" / report.BURIED_DIR,
                    ignore=shutil.ignore_patterns("*.csv"))
    # a packing present, so that the report goes straight to the run
    (tmp_path / "examples" / report.BURIED_DIR / "sand_dob50_11mm.csv").write_text("x\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(report, "run", fake_run)
    with pytest.raises(Ran) as got:
        report.main(["buried", "--out", "out", "--cases", "dob50_wet"])
    assert got.value.args[0] == (tmp_path / "examples" / report.BURIED_DIR
                                 / "dob50_wet.toml").resolve()


@pytest.mark.parametrize("which", ["airblast", "buried"])
def test_missing_decks_are_refused_before_any_run(tmp_path, monkeypatch, capsys, which):
    monkeypatch.setattr(report, "CHECKOUT_EXAMPLES", tmp_path / "site-packages" / "examples")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(report, "run", fake_run)
    assert report.main([which, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "--examples DIR" in err and str(tmp_path / "examples") in err
    assert not (tmp_path / "out").exists()
    # and the same with a folder given that lacks them
    assert report.main([which, "--out", str(tmp_path / "out"),
                        "--examples", str(tmp_path)]) == 2
    assert "--examples DIR" in capsys.readouterr().err
