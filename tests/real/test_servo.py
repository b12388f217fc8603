"""The Servo API: a recorded arm run replayed frame by frame, and the servo on its own."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pinocchio as pin
import pytest
import yaml

from legvs.camera.calibration import Calibration
from legvs.cli import main as cli
from legvs.core.geometry import plane_parameters
from legvs.errors import InputError
from legvs.real.servo import Servo
from legvs.runs import build, execute
from legvs.scenario import spec as scenario

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    """A 12-iteration ER2 run on the MuJoCo UR5 at 320x240, its PNG frames and goal image."""
    tmp = tmp_path_factory.mktemp("replay")
    path = tmp / "er2.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "backend": "mujoco",
                "camera": {"resolution": [320, 240]},
                "start": {"translation": [0.03, -0.02, -0.1], "rpy_deg": [5.0, -4.0, 10.0]},
                "control": {"max_iterations": 12, "max_linear": 0.05},
                "output": {"plots": False},
            }
        )
    )
    sc = scenario.load(path)
    prep = build.prepare(sc, str(path))
    saved: dict[str, object] = {"frames": []}

    class SaveFrames:  # an execute.FrameSink: the raw frames, as PNG (lossless)
        def __init__(self, sim) -> None:
            self.sim = sim
            T_wo = sim.target.T_wo
            sim.reset(sim.arm.inverse_kinematics(T_wo * prep.T_oc_star))  # as simulate_arm
            saved["goal"] = sim.render()
            saved["goal_plane"] = plane_parameters(sim.T_wc.actInv(T_wo))
            saved["T_wo"] = T_wo

        def add(self, k, obs) -> None:
            png = tmp / f"frame_{k:03d}.png"
            cv2.imwrite(str(png), cv2.cvtColor(self.sim.last_frame, cv2.COLOR_RGB2BGR))
            saved["frames"].append(png)

        def close(self) -> None:
            pass

    res = execute.execute(prep, tmp / "run", video=True, sinks=[SaveFrames])
    cv2.imwrite(str(tmp / "goal.png"), cv2.cvtColor(saved["goal"], cv2.COLOR_RGB2BGR))
    return path, prep, res.trajectory, saved, tmp


def test_run_videos_are_h264(recorded_run):
    *_, tmp = recorded_run
    import imageio_ffmpeg

    for name in ("camera.mp4", "arm.mp4"):
        reader = imageio_ffmpeg.read_frames(str(tmp / "run" / name))
        meta = next(reader)
        n = sum(1 for _ in reader)
        assert meta["codec"] == "h264" and meta["size"] == (320, 240) and n == 12


def test_servo_step_replays_the_recorded_run(recorded_run):
    path, prep, tr, saved, tmp = recorded_run
    assert tr.iterations == 12
    cal = Calibration.from_intrinsics(prep.plan.world.camera.intrinsics)
    servo = Servo.from_scenario(path, calibration=cal)  # the scenario's vision, as legvs run
    servo.teach(
        cv2.cvtColor(cv2.imread(str(tmp / "goal.png")), cv2.COLOR_BGR2RGB), saved["goal_plane"]
    )
    assert np.allclose(servo.goal.s_star, tr.s_star, rtol=0, atol=1e-12)
    assert np.allclose(servo.goal.L_star, tr.L_star, rtol=0, atol=1e-12)
    for k, png in enumerate(saved["frames"]):
        T_wc = pin.SE3(tr.T_wc[k])
        plane = plane_parameters(T_wc.actInv(saved["T_wo"]))  # the run's plane (simulated poses)
        frame = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB)
        v = servo.step(frame, plane=plane, T_wc=T_wc)
        assert servo.status == "running"
        assert np.allclose(servo.error, tr.error[k], rtol=0, atol=1e-12)
        assert np.allclose(v, tr.v_c[k], rtol=1e-9, atol=1e-12)
    # The record, saved like legvs run's.
    summary = servo.save(tmp / "replay")
    assert summary["iterations"] == 12 and summary["status"] == "stopped"
    npz = np.load(tmp / "replay" / "trajectory.npz")
    assert np.allclose(npz["s"], tr.s, atol=1e-12) and np.allclose(npz["v_c"], tr.v_c, rtol=1e-9)
    assert np.allclose(npz["T_wc"], tr.T_wc)
    header = (tmp / "replay" / "trajectory.csv").read_text().splitlines()[0]
    assert header == (tmp / "run" / "trajectory.csv").read_text().splitlines()[0]


def test_legvs_detect_replays_the_recorded_s(recorded_run, capsys):
    path, prep, tr, saved, tmp = recorded_run
    from legvs.camera.calibration import write_opencv

    cal = tmp / "sim_cam.xml"
    write_opencv(cal, Calibration.from_intrinsics(prep.plan.world.camera.intrinsics))
    argv = ["detect", *map(str, saved["frames"]), "--target", str(path), "--calibration", str(cal)]
    argv += ["--goal", str(tmp / "goal.png"), "--json"]
    assert cli.main(argv) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(lines) == 12
    s = np.array([rec["s"] for rec in lines])
    # The run's Z* is 1/C* at the IK solution, detect's the scenario's 0.5 m: an differs by
    # the IK's tolerance (about 3e-12 measured), the other features not at all.
    assert np.abs(s - tr.s).max() < 1e-10, np.abs(s - tr.s).max(axis=0)


def test_servo_status_limits_and_lost_target(tmp_path):
    path = tmp_path / "sq.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "backend": "kinematic",
                "target": {"shape": "square"},
                "control": {"gain": 2.0, "max_linear": 0.01, "max_angular": 0.02},
            }
        )
    )
    servo = Servo.from_scenario(path)  # the pinhole of camera.resolution and fovy_deg
    assert servo.status == "ready" and servo.error is None
    intr = servo.calibration.intrinsics()

    def frame_at(depth: float) -> np.ndarray:
        """The square seen from ``depth`` [m]: dots drawn at the projected points."""
        big = np.full((480 * 4, 640 * 4), 255, np.uint8)
        for x, y in np.array([[-0.1, 0.1], [0.1, 0.1], [0.1, -0.1], [-0.1, -0.1]]) / depth:
            u, v = intr.to_pixels(np.array([[x, y]]))[0]
            cv2.circle(
                big,
                (round((4 * u + 1.5) * 16), round((4 * v + 1.5) * 16)),
                4 * 7 * 16,
                0,
                -1,
                cv2.LINE_8,
                4,
            )
        return cv2.resize(big, (640, 480), interpolation=cv2.INTER_AREA)

    frame = frame_at(0.6)
    v = servo.step(frame)
    assert servo.status == "running" and servo.error[2] > 0.05  # an = Z* sqrt(a*/a) grows
    assert np.linalg.norm(v[:3]) <= 0.01 + 1e-12 and np.linalg.norm(v[3:]) <= 0.02 + 1e-12
    assert v[2] > 0  # too far (an > an*): forward, along the optical axis
    lost = servo.step(np.full((480, 640), 255, np.uint8))
    assert servo.status == "target_lost" and "expected 4 dots" in servo.message
    assert np.array_equal(lost, np.zeros(6)) and servo.trajectory().iterations == 1
    # seen from 0.3 m, closer than the goal, the square comes nearer the border than a
    # margin the goal keeps (170 px of its 177): an's own error already backs the camera
    # away, the guard's reference an / f^3 (legvs.control.visibility) backs it away harder
    spec = yaml.safe_load(path.read_text())
    spec["control"] |= {"max_linear": None, "max_angular": None}
    v_z = {}
    for margin in (None, 170):
        spec["control"]["visibility_margin"] = margin
        path.write_text(yaml.safe_dump(spec))
        s = Servo.from_scenario(path)
        v_z[margin] = s.step(frame_at(0.3))[2]
        assert s.status == "running" and s.error[2] < -0.05  # the record: the true s - s*
    assert v_z[170] < v_z[None] < 0
    # a margin the goal image does not keep is refused
    spec["control"]["visibility_margin"] = 200
    path.write_text(yaml.safe_dump(spec))
    with pytest.raises(InputError, match=r"at most 176\.9 px"):
        Servo.from_scenario(path)


def test_servo_on_noisy_frames_ends_converged_at_the_goal(tmp_path):
    """Frames drawn from the camera's true pose, with 2 grey levels of noise: |s - s*|
    levels off at the frames' own jitter, and the servo stops there, converged."""
    from legvs.core.geometry import integrate, project, transform_points
    from legvs.loop.status import goal_error
    from legvs.targets import offset_pose

    path = tmp_path / "quad.yaml"
    spec = {"backend": "kinematic", "target": {"shape": "quadrilateral"},
            "camera": {"resolution": [320, 240]}, "control": {"gain": 2.0}}  # fmt: skip
    path.write_text(yaml.safe_dump(spec))
    servo = Servo.from_scenario(path)
    intr = servo.calibration.intrinsics()
    p_w = servo.target.points_3d
    rng = np.random.default_rng(5)

    def frame_from(T_wc: pin.SE3) -> np.ndarray:
        big = np.full((240 * 4, 320 * 4), 255, np.uint8)
        for u, v in intr.to_pixels(project(transform_points(T_wc.inverse(), p_w))):
            centre = (round((4 * u + 1.5) * 16), round((4 * v + 1.5) * 16))
            cv2.circle(big, centre, 4 * 5 * 16, 0, -1, cv2.LINE_8, 4)
        frame = cv2.resize(big, (320, 240), interpolation=cv2.INTER_AREA).astype(float)
        return np.clip(frame + rng.normal(0.0, 2.0, frame.shape), 0, 255).astype(np.uint8)

    T_star = servo.T_oc_star
    servo.teach(frame_from(T_star))
    T = offset_pose(servo.target, T_star, [0.01, -0.01, -0.03], [3.0, -2.0, 5.0])
    for _ in range(600):
        v = servo.step(frame_from(T))
        if servo.status not in ("ready", "running"):
            break
        T = integrate(T, v, servo.config.dt)
    assert servo.status == "converged", servo.message
    assert "stopped decreasing" in servo.message
    rec = servo.trajectory()
    e = np.linalg.norm(rec.error, axis=1)
    assert e[-1] > 10 * servo.config.feature_tol  # not by the feature tolerance: the jitter
    n = rec.summary()["stall_iterations"]
    assert n == 45 and rec.iterations > n  # 3 / (2 / s x 1/30 s)
    h = n // 2  # the mean log |s - s*| of the last half window is no lower than before it
    assert np.log(e[-h:]).mean() > np.log(e[-2 * h : -h]).mean() - 0.01
    et, er = goal_error(T, T_star.homogeneous[None])
    assert et < 2e-3 and er < 0.2, (et, er)


def test_cartesian_wiring_of_docs_real_robot():
    """docs/real-robot.md: the tool's twist is T_tool_c.act(v_c); J_c q_dot realizes v_c."""
    from legvs.robot.arm import Arm
    from legvs.robot.assets import robot_description

    T_tool_c = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.01, 0.05, 0.02]))
    arm = Arm(robot_description("ur5"), T_tool_c)
    q = np.array(arm.q_home) + 0.1
    v_c = np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.02])
    q_dot = arm.joint_velocities(q, v_c, 1 / 30).q_dot
    assert np.allclose(arm.camera_jacobian(q) @ q_dot, v_c, atol=1e-6)
    tool = arm.model.getFrameId(arm.description.tool_frame)
    J_tool = pin.computeFrameJacobian(arm.model, arm.data, q, tool, pin.LOCAL)
    tw_tool = T_tool_c.act(pin.Motion(v_c))
    assert np.allclose(J_tool @ q_dot, tw_tool.vector, atol=1e-6)
    R, p = T_tool_c.rotation, T_tool_c.translation
    assert np.allclose(tw_tool.linear, R @ v_c[:3] - np.cross(R @ v_c[3:], p))


SHIPPED = sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_servo_step_reproduces_the_rendered_run_of_every_shipped_scenario(name, tmp_path):
    """Frames rendered by the MuJoCo backend (as measured: supersampled, full view), replayed
    through Servo.step with the scenario's own settings, give the run's s and v_c."""
    path = ROOT / "scenarios" / f"{name}.yaml"
    overrides = ["backend=mujoco", "control.max_iterations=8", "output.plots=false"]
    overrides += ["noise.pixel_sigma=0", "noise.frame_sigma=0"]
    sc = scenario.load(path, overrides)
    prep = build.prepare(sc, str(path))
    frames: list[tuple[np.ndarray, np.ndarray]] = []
    goal: dict[str, np.ndarray] = {}

    class Frames:  # an execute.FrameSink: every measured frame, rendered whole
        def __init__(self, sim) -> None:
            self.sim = sim
            sim.reset(prep.plan.goal)  # the goal as the run teaches it
            goal["frame"] = sim.render()
            goal["plane"] = sim.observe(noisy=False).plane

        def add(self, k, obs) -> None:
            frames.append((self.sim.render(), obs.plane))

        def close(self) -> None:
            pass

    tr = execute.simulate(prep, sinks=[Frames])
    assert tr.iterations >= 2, tr.message
    cal = Calibration.from_intrinsics(prep.plan.world.camera.intrinsics)
    servo = Servo.from_scenario(path, calibration=cal, overrides=overrides)
    servo.teach(goal["frame"], goal["plane"])
    assert np.allclose(servo.goal.s_star, tr.s_star, rtol=0, atol=1e-9)
    for k, (frame, plane) in enumerate(frames):
        v = servo.step(frame, plane=plane)
        assert np.allclose(servo.last.s, tr.s[k], rtol=0, atol=1e-9), (k, servo.last.s - tr.s[k])
        assert np.allclose(v, tr.v_c[k], rtol=0, atol=1e-9), (k, v - tr.v_c[k])


def test_servo_refuses_bad_inputs_before_recording_and_saves_strict_json(tmp_path):
    path = tmp_path / "sq.yaml"
    path.write_text(yaml.safe_dump({"backend": "kinematic", "target": {"shape": "square"},
                                    "output": {"plots": False}}))  # fmt: skip
    servo = Servo.from_scenario(path)
    white = np.full((480, 640), 255, np.uint8)
    for bad in (np.eye(3), "pose", np.full((4, 4), np.inf)[:3]):
        with pytest.raises(InputError, match="T_wc"):
            servo.step(white, T_wc=bad)
    for frame, match in (
        (white.astype(np.int64) * 2, r"\[0, 255\]"),
        (white.astype(bool), "dtype"),
        (white.astype(complex), "dtype"),
        (white / 255.0, r"\[0, 1\]"),
        (np.zeros((48, 64), np.uint8), "calibrated size"),
    ):
        with pytest.raises(InputError, match=match):
            servo.step(frame)
    assert servo.trajectory().iterations == 0 and servo.status == "ready"
    servo.step(white)  # a frame without the target: target_lost, nothing recorded
    summary = servo.save(tmp_path / "rec")
    text = (tmp_path / "rec" / "summary.json").read_text()
    assert "NaN" not in text and json.loads(text)["status"] == summary["status"] == "target_lost"
