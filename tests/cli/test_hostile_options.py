"""Command-line options read with their bounds (``legvs.cli.options``), portable folder
names, and the smaller hostile inputs: one line and exit 2 each, nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import TINY

from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.records.files import folder_name, resumable_folder


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return path


@pytest.mark.parametrize(
    ("options", "words"),
    [
        (["basin", "--scale", "1e300"], "argument --scale: expected a number in (0, 100]"),
        (["basin", "--scale", "inf"], "argument --scale: expected a number"),
        (["basin", "--scale", "nan"], "argument --scale: expected a number"),
        (["basin", "--scale", "0"], "argument --scale: expected a number"),
        (["basin", "--grid", "1" * 6000], "argument --grid: expected an integer in [2, 201]"),
        (["basin", "--grid", "100000"], "argument --grid: expected an integer in [2, 201]"),
        (["basin", "--ring-runs", "0"], "argument --ring-runs: expected an integer"),
        (["sweep", "--runs", "1e400"], "argument --runs: expected an integer in [1, 1000000]"),
        (["sweep", "--runs", "1", "--noise", "0,inf"], "argument --noise: expected 1 to 1000"),
        (["sweep", "--runs", "1", "--noise", "1e400"], "argument --noise: expected"),
        (["sweep", "--runs", "1", "--seed", "-1"], "argument --seed: expected an integer in [0,"),
        (["sweep", "--runs", "1", "--workers", "0"], "argument --workers: expected an integer"),
        (["sweep", "--runs", "1", "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_numeric_options_out_of_their_bounds_are_one_line(tmp_path, capsys, options, words):
    out = tmp_path / "out"
    argv = [options[0], str(_scenario(tmp_path)), *options[1:], "--out", str(out)]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_basin_plan_from_the_api_is_bounded_too():
    from legvs.runs.basin import BasinPlan

    for bad in ({"scale": 1e300}, {"scale": float("nan")}, {"grid": 10**6}, {"rings": -1}):
        with pytest.raises(InputError, match=r"^--"):
            BasinPlan(**bad)


def test_sweep_ranges_are_bounded_where_they_are_read(tmp_path, capsys):
    sc = _scenario(tmp_path)
    assert cli.main(["validate", str(sc), "--set", "sweep.translation_range=[1e300, 0, 0]"]) == 2
    assert "sweep.translation_range: expected ranges in [0, 100] m" in capsys.readouterr().err
    assert cli.main(["validate", str(sc), "--set", "sweep.rotation_range_deg=[0, 0, 1e9]"]) == 2
    assert "sweep.rotation_range_deg: expected ranges in [0, 180] deg" in capsys.readouterr().err


def test_folder_names_are_portable():
    assert folder_name("sq-geometric:invariants=pxpy-20260101-000000") == (
        "sq-geometric+invariants=pxpy-20260101-000000"
    )
    assert folder_name('a\nb c*?<>|"\\d') == "a_b_c_______d"
    assert folder_name("légende-1.5,2@x") == "légende-1.5,2@x"


def test_an_older_folder_spelling_is_resumed(tmp_path):
    (tmp_path / "a:b-sweep-0").mkdir()
    assert resumable_folder(tmp_path, "a:b-sweep-0") == tmp_path / "a:b-sweep-0"
    assert resumable_folder(tmp_path, "a:c-sweep-0") == tmp_path / "a+c-sweep-0"
    (tmp_path / "a+b-sweep-0").mkdir()
    assert resumable_folder(tmp_path, "a:b-sweep-0") == tmp_path / "a+b-sweep-0"


def test_a_run_with_set_options_writes_a_folder_without_a_colon(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sc = _scenario(tmp_path)
    assert cli.main(["run", str(sc), "--features", "geometric:invariants=pxpy"]) in (0, 1)
    (folder,) = (tmp_path / "runs").iterdir()
    assert folder.name.startswith("s-geometric+invariants=pxpy-") and ":" not in folder.name


@pytest.mark.parametrize("name", ['"a\\nb"', '"tab\\there"', '"bell\\a"'])
def test_a_scenario_name_with_a_control_character_is_refused(tmp_path, capsys, name):
    assert cli.main(["validate", str(_scenario(tmp_path)), "--set", f"name={name}"]) == 2
    assert "name: expected a name of at most 100 printable characters" in capsys.readouterr().err


def test_detect_on_a_directory_says_it_is_one(tmp_path, capsys):
    folder = tmp_path / "frames"
    folder.mkdir()
    argv = ["detect", str(folder), "--target", str(_scenario(tmp_path)), "--json"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert (
        err.count("\n") == 1 and "frames: expected an image or video file, got a directory" in err
    )


def test_numpy_warnings_never_precede_the_error_line(tmp_path, capfd):
    """Coordinates of 1e20 in a scenario's custom points: refused or run, never a
    RuntimeWarning printed first."""
    data = dict(TINY, target={"shape": "custom", "points": [[1e20, 0], [0, 1], [1, 1], [1, 0]]})
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(data))
    rc = cli.main(["validate", str(path)])
    err = capfd.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Warning" not in err, err
    assert np.isfinite(1e20)


def test_a_basin_slice_of_no_width_is_refused_before_any_run(tmp_path, capsys):
    data = dict(TINY, sweep={"translation_range": [0, 0.05, 0.1]})
    path = tmp_path / "flat.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert cli.main(["basin", str(path), "--grid", "2", "--rings", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "sweep.translation_range: expected a range > 0 along tx" in err and not out.exists()
