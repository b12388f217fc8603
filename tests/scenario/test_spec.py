"""Scenario files: shipped ones validate, every class of bad input is a one-line exit 2."""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.scenario import spec as scenario
from legvs.sim.kinematic import FreeFlyingCamera

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.yaml"))


def test_every_shipped_scenario_validates():
    assert {p.stem for p in SHIPPED} >= {"er1", "er2", "sim_square", "sim_quad", "region"}
    assert cli.main(["validate", *map(str, SHIPPED)]) == 0


def test_docs_table_is_generated_from_the_schema():
    from studies import scenario_docs

    assert scenario_docs.is_current(), "docs/scenarios.md is stale: run scripts/scenario_docs.py"


def test_exponent_floats_read_as_numbers():
    # PyYAML (YAML 1.1) alone reads 1e-6 as a string
    sc = scenario.load(ROOT / "scenarios" / "er2.yaml", ["control.feature_tol=1e-9"])
    assert sc.control.feature_tol == 1e-9
    assert scenario.load(ROOT / "scenarios" / "er2.yaml", ["name=1e5x"]).name == "1e5x"


def test_resolved_scenario_round_trips():
    sc = scenario.load(ROOT / "scenarios" / "er2.yaml")
    again = scenario.from_mapping(yaml.safe_load(yaml.safe_dump(scenario.to_mapping(sc))))
    assert again == sc


def test_a_target_section_holds_its_kinds_keys_only():
    sc = scenario.load(ROOT / "scenarios" / "er2.yaml")
    flat = scenario.to_mapping(sc)  # a record may hold every kind's keys at their defaults
    flat["target"] |= {"weight": {"band": 0.75, "inset": 2.0}, "threshold": 0.5, "image": None}
    with pytest.raises(InputError, match=r"target.weight: expected one of \[.*\] for kind points"):
        scenario.from_mapping(flat)
    assert scenario.from_mapping(scenario.recorded_mapping(flat)) == sc


@pytest.mark.parametrize(
    ("content", "key", "fragment"),
    [
        ({"contrl": {"gain": 1}}, "contrl", "unknown key"),
        ({"control": {"gian": 1}}, "control.gian", "unknown key"),
        ({"control": {"gain": -1}}, "control.gain", "positive"),
        ({"control": {"gain": "fast"}}, "control.gain", "finite number"),
        ({"control": {"max_iterations": 1.5}}, "control.max_iterations", "integer"),
        ({"camera": {"resolution": [0, 480]}}, "camera.resolution", "between 16 and 4096"),
        ({"camera": {"resolution": [640]}}, "camera.resolution", "list of 2"),
        ({"backend": "gazebo"}, "backend", "one of ['kinematic', 'mujoco']"),
        ({"features": {"set": "hu"}}, "features.set", "one of"),
        ({"features": {"options": {"rho": "a"}}}, "features.options.rho", "float"),
        ({"target": {"shape": "custom"}}, "target.points", "custom"),
        ({"start": {"translation": [0, 0, 5.0]}}, "start", "in view"),
        ({"start": {"translation": [2.0, 0.0, -1.5]}}, "start", "in view"),
        ({"start": {"translation": [0.0, 0.0, -1.2]}}, "start", "reach"),
        ({"start": {"joints": [0, 0, 0]}}, "start.joints", "6 angles"),
        ({"noise": {"pixel_sigma": -1}}, "noise.pixel_sigma", ">= 0"),
    ],
)
def test_invalid_input_exits_2_with_the_key_path(tmp_path, capsys, content, key, fragment):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(content))
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}" in err and fragment in err and "Traceback" not in err
    assert err.count("\n") == 1
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()  # rejected before anything ran


def test_yaml_syntax_and_missing_file(tmp_path, capsys):
    bad = tmp_path / "broken.yaml"
    bad.write_text("control: {gain: [\n")
    assert cli.main(["validate", str(bad)]) == 2
    assert "valid YAML" in capsys.readouterr().err
    assert cli.main(["run", str(tmp_path / "none.yaml")]) == 2
    assert "readable scenario file" in capsys.readouterr().err
    with pytest.raises(InputError, match=r"--set: expected key.path=value"):
        scenario.load(ROOT / "scenarios" / "er2.yaml", ["control.gain"])


def small(tmp_path, **extra) -> Path:
    data = {
        "backend": "kinematic",
        "start": {"translation": [0.05, -0.05, -0.2], "rpy_deg": [5, -5, 10]},
        "control": {"max_iterations": 1200},
        **extra,
    }
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_run_end_to_end_writes_every_output(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", str(small(tmp_path)), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "scenario",
        "features",
        "backend",
        "status",
        "converged",
        "iterations",
        "sim_time_s",
        "wall_time_s",
        "final_feature_error",
        "final_translation_error_m",
        "final_rotation_error_deg",
        "min_condition_number",
        "max_condition_number",
    ):
        assert key in summary
    assert summary["status"] == "converged" and summary["final_translation_error_m"] < 1e-3
    for name in ("trajectory.npz", "trajectory.csv", "scenario.yaml", "run.png", "run.pdf"):
        assert (out / name).stat().st_size > 0
    # The resolved scenario repeats the run exactly.
    again = tmp_path / "again"
    assert cli.main(["run", str(out / "scenario.yaml"), "--out", str(again)]) == 0
    a, b = np.load(out / "trajectory.npz"), np.load(again / "trajectory.npz")
    assert np.array_equal(a["s"], b["s"])
    assert "status     converged" in capsys.readouterr().out


def test_not_converged_exits_1(tmp_path):
    path = small(tmp_path, control={"max_iterations": 5})
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) == 1
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "max_iterations"


@pytest.mark.parametrize(
    ("exc", "status", "code"),
    [(KeyboardInterrupt, "interrupted", 130), (RuntimeError, "failed", 3)],
)
def test_interrupted_or_failed_run_still_writes_its_record(
    tmp_path, monkeypatch, exc, status, code
):
    real_step = FreeFlyingCamera.step
    calls = {"n": 0}

    def step(self, v_c, dt):
        calls["n"] += 1
        if calls["n"] == 20:
            raise exc("stop here")
        real_step(self, v_c, dt)

    monkeypatch.setattr(FreeFlyingCamera, "step", step)
    out = tmp_path / "o"
    no_floor = ["--set", "control.floor_factor=0"]  # its measurement steps the camera too
    assert cli.main(["run", str(small(tmp_path)), "--out", str(out), *no_floor]) == code
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == status and summary["iterations"] == 20
    assert len(np.load(out / "trajectory.npz")["t"]) == 20


@pytest.mark.slow
def test_compare_and_arm_video_at_320(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "backend": "mujoco",
                "camera": {"resolution": [320, 240]},
                "start": {"translation": [0.0, 0.0, -0.1]},
                "control": {"max_iterations": 30},
            }
        )
    )
    out = tmp_path / "arm"
    assert cli.main(["run", str(path), "--out", str(out), "--video"]) == 1  # 30 its: not yet
    for name in ("camera.mp4", "arm.mp4"):  # one frame per iteration, at the run's size
        video = cv2.VideoCapture(str(out / name))
        try:
            assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == 30, name
            assert (video.get(cv2.CAP_PROP_FRAME_WIDTH), video.get(cv2.CAP_PROP_FRAME_HEIGHT)) == (
                320,
                240,
            )
            ok, frame = video.read()
            assert ok and frame.std() > 5, name  # a picture, not a blank frame
        finally:
            video.release()
    assert "q" in np.load(out / "trajectory.npz")
    assert not list(out.glob(".*.part.mp4"))  # written beside, renamed when finished
    cmp_dir = tmp_path / "cmp"
    assert cli.main(["compare", str(small(tmp_path)), "--out", str(cmp_dir)]) == 0  # both converge
    rows = json.loads((cmp_dir / "comparison.json").read_text())
    assert [r["features"] for r in rows] == ["legendre", "geometric"]
    assert [r["status"] for r in rows] == ["converged", "converged"]
    assert (cmp_dir / "comparison.png").exists() and "| legendre |" in (
        cmp_dir / "comparison.md"
    ).read_text()


def test_view_without_a_display_says_so(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["run", str(ROOT / "scenarios" / "er2.yaml"), "--view"]) == 2
    assert "no display" in capsys.readouterr().err


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="needs Xvfb (Debian package xvfb)")
def test_view_runs_the_servo_in_mujocos_viewer(tmp_path):
    """``--view`` on a virtual display: the viewer opens, the run ends, the process exits
    cleanly (no GLX error, no segfault at exit) and the run is recorded as without `--view`."""
    # -displayfd: Xvfb picks a free display and prints its number once it accepts clients.
    xvfb = subprocess.Popen(
        ["Xvfb", "-displayfd", "1", "-screen", "0", "1024x768x24"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    try:
        ready, _, _ = select.select([xvfb.stdout], [], [], 60)  # Xvfb may fail to start
        assert ready, "Xvfb printed no display within 60 s"
        display = ":" + xvfb.stdout.readline().strip()
        env = dict(os.environ, DISPLAY=display)
        env.pop("MUJOCO_GL", None)
        res = subprocess.run(
            [sys.executable, "-m", "legvs.cli.main", "run", str(ROOT / "scenarios" / "er2.yaml"),
             "--view", "--set", "control.max_iterations=20", "--out", str(tmp_path / "run")],
            env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=30)
    assert res.returncode == 1, res.stderr  # 20 iterations: not converged, but ran
    assert "max_iterations: 20 iterations" in res.stdout
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())  # recorded as `run`
    assert summary["iterations"] == 20 and summary["status"] == "max_iterations"
    assert (tmp_path / "run" / "trajectory.npz").is_file()
