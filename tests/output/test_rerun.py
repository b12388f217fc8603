"""Rerun recordings (.rrd) of runs, replays and the arm, read back through Rerun's own API."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bagdata import CALIBRATION, frames, scenario, write_bag

pytest.importorskip("rerun")

from legvs.cli import main as cli
from legvs.output.rerun import RERUN_VERSION, RerunLog


def read(path: Path) -> dict[str, list]:
    """``entity -> [(column, values), ...]`` of a recording (rerun.chunk.RrdReader)."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for chunk in RrdReader(str(path)).store().stream():
        batch = chunk.to_record_batch()
        out.setdefault(str(chunk.entity_path), []).append(batch)
    return out


def column(rec: dict, entity: str, name: str) -> list:
    return [v for b in rec[entity] if name in b.schema.names for v in b.column(name).to_pylist()]


def test_the_pinned_rerun_writes_what_it_reads():
    import rerun

    assert rerun.__version__ == RERUN_VERSION


def test_a_replay_records_frames_detections_goal_error_and_twist(tmp_path, capsys):
    bag = write_bag(tmp_path / "bag", frames())
    rrd = tmp_path / "replay.rrd"
    argv = ["replay", str(bag), "--target", str(scenario(tmp_path)), "--quiet"]
    rc = cli.main([*argv, "--out", str(tmp_path / "run"), "--rerun", str(rrd)])
    assert rc == 1, capsys.readouterr().err
    rec = read(rrd)
    record = np.load(tmp_path / "run" / "trajectory.npz")
    assert len(column(rec, "/world/camera/image", "Image:buffer")) == 3
    detected = column(rec, "/world/camera/image/detected", "Points2D:positions")
    assert len(detected) == 3 and len(detected[0]) == 4  # four dots in each frame
    xy = np.array(detected[0]) - 0.5  # rerun's pixel corners at 0
    assert np.abs(CALIBRATION.undistort_points(xy) - record["xy"][0]).max() < 1e-6
    assert len(column(rec, "/world/camera/image/goal", "Points2D:positions")) == 3
    norms = [v[0] for v in column(rec, "/error/norm", "Scalars:scalars")]
    assert np.allclose(norms, np.linalg.norm(record["error"], axis=1), rtol=1e-6)
    vx = [v[0] for v in column(rec, "/twist/vx", "Scalars:scalars")]
    assert np.array_equal(vx, record["v_c"][:, 0])


def test_a_runs_recording_holds_its_camera_poses(tmp_path, capsys):
    sc = str(Path(__file__).parents[2] / "scenarios" / "sim_quad.yaml")
    rrd = tmp_path / "run.rrd"
    argv = ["run", sc, "--out", str(tmp_path / "run"), "--rerun", str(rrd), "--quiet"]
    rc = cli.main([*argv, "--set", "control.max_iterations=20"])
    assert rc in (0, 1), capsys.readouterr().err
    record = np.load(tmp_path / "run" / "trajectory.npz")
    rec = read(rrd)
    t = np.array(column(rec, "/world/camera", "Transform3D:translation")).reshape(-1, 3)
    assert t.shape == (20, 3) and np.allclose(t, record["T_wc"][:, :3, 3], atol=1e-6)


def test_a_recording_replaces_a_planted_link_instead_of_writing_through_it(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    out = tmp_path / "run.rrd"
    out.symlink_to(victim)
    with RerunLog(out) as log:
        log.rr.log("/x", log.rr.Scalars([1.0]), recording=log.rec)
    assert victim.read_text() == "keep"
    assert not out.is_symlink() and out.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_the_arm_is_drawn_from_its_urdf(tmp_path):
    from legvs.robot.arm import Arm
    from legvs.robot.assets import robot_description
    from legvs.sim.models import HAND_EYE_DEFAULT

    arm = Arm(robot_description("ur5"), HAND_EYE_DEFAULT)
    with RerunLog(tmp_path / "arm.rrd") as log:
        for k in range(2):
            log.arm(k, 0.1 * k, arm, arm.q_home + 0.1 * k)
    rec = read(tmp_path / "arm.rrd")
    links = [e for e in rec if e.startswith("/world/arm/")]
    assert len(links) >= 6 and all(column(rec, e, "Asset3D:blob") for e in links)
    wrist = next(e for e in links if "wrist_3" in e)
    t = np.array(column(rec, wrist, "Transform3D:translation")).reshape(-1, 3)
    import pinocchio as pin

    for k in range(2):
        pin.framesForwardKinematics(arm.model, arm.data, arm.q_home + 0.1 * k)
        link = arm.data.oMf[arm.model.getFrameId("wrist_3_link")].translation
        assert np.linalg.norm(t[k] - link) < 0.2  # the mesh's origin near its link
    assert not np.allclose(t[0], t[1])


def test_compare_writes_one_recording_per_feature_set(tmp_path, capsys):
    sc = str(Path(__file__).parents[2] / "scenarios" / "sim_quad.yaml")
    argv = ["compare", sc, "--features", "legendre,geometric:invariants=pxpy", "--quiet"]
    rrd = tmp_path / "cmp.rrd"
    argv += ["--out", str(tmp_path / "cmp"), "--rerun", str(rrd)]
    rc = cli.main([*argv, "--set", "control.max_iterations=10", "--set", "output.plots=false"])
    assert rc in (0, 1), capsys.readouterr().err
    for name in ("legendre", "geometric_invariants_pxpy"):
        rec = read(tmp_path / f"cmp-{name}.rrd")
        assert len(column(rec, "/error/norm", "Scalars:scalars")) == 10
