"""From a :class:`~legvs.scenario.Scenario` to a recorded run on disk.

:func:`prepare` turns the scenario into runtime objects and checks, before anything runs,
that the desired and start poses are reachable (IK inside the joint limits for the arm,
target in view for both backends). :func:`execute` runs it and always writes its outputs,
even when the run is interrupted or fails midway (:func:`write_outputs`).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
import pinocchio as pin
import yaml

from legvs.assets import RobotDescription, robot_description
from legvs.camera import Intrinsics
from legvs.control import AdaptiveGain, ServoLaw
from legvs.errors import InputError, TargetLost, UnreachableError
from legvs.features.base import FeatureSet
from legvs.features.registry import make_feature_set
from legvs.geometry import project, transform_points
from legvs.runner import RunConfig, Trajectory, simulate_arm, simulate_kinematic
from legvs.scenario import Scenario, to_mapping
from legvs.sim.observation import Observation
from legvs.targets import TARGETS, Target, desired_pose, offset_pose

if TYPE_CHECKING:
    from legvs.sim.mujoco import EyeInHand


class FrameSink(Protocol):
    """Receives each iteration of an arm run (video recorder, interactive viewer)."""

    def add(self, k: int, obs: Observation) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class Prepared:
    """A scenario's runtime objects.

    Attributes:
        scenario: The validated scenario.
        features: The (unbound) feature set.
        target: The target geometry (object frame).
        law, config: Servo law and loop settings.
        T_oc_star, T_oc0: Desired and start camera poses in the target frame
            (``T_oc0`` is None when the start is a joint configuration).
        intrinsics: Camera intrinsics.
        robot: The arm's description (``mujoco``), else None.
    """

    scenario: Scenario
    features: FeatureSet
    target: Target
    law: ServoLaw
    config: RunConfig
    T_oc_star: pin.SE3
    T_oc0: pin.SE3 | None
    intrinsics: Intrinsics
    robot: RobotDescription | None


def _robot(sc: Scenario) -> RobotDescription:
    r = sc.robot
    desc = robot_description(r.name)
    if r.urdf is not None:  # any other example-robot-data arm: its own chain, gains by rule
        desc = RobotDescription("custom", r.urdf, r.tool_frame or "", None, None)
    if r.q_home is not None:
        desc = dataclasses.replace(desc, q_home=r.q_home)
    return desc


def _in_view(intr: Intrinsics, target: Target, T_oc: pin.SE3) -> bool:
    p = transform_points(T_oc.inverse(), target.points_3d)
    return bool(np.all(p[:, 2] > 1e-3)) and intr.in_view(project(p))


def prepare(sc: Scenario, source: str = "<scenario>") -> Prepared:
    """Build and check everything a run needs; nothing is simulated.

    Raises:
        InputError: ``"<source>: key.path: ..."`` for an unreachable or out-of-view pose.
    """
    t = sc.target
    pts = np.array(t.points if t.shape == "custom" else TARGETS[t.shape], dtype=float)
    target = Target(pts, t.kind)
    c = sc.control
    gain = (
        AdaptiveGain(float(c.gain["l0"]), float(c.gain["linf"]), float(c.gain["slope"]))
        if isinstance(c.gain, dict)
        else c.gain
    )
    law = ServoLaw(
        gain,
        c.interaction,
        c.pseudo_inverse,
        c.damping,
        max_linear=c.max_linear,
        max_angular=c.max_angular,
    )
    config = RunConfig(
        1.0 / sc.camera.rate_hz,
        c.max_iterations,
        c.feature_tol,
        c.translation_tol,
        c.rotation_tol,
        c.divergence,
        c.goal_translation_tol,
        c.goal_rotation_tol,
    )
    T_star = offset_pose(
        target, desired_pose(target, sc.desired.depth), sc.desired.translation, sc.desired.rpy_deg
    )
    T_oc0 = None
    if sc.start.joints is None:
        T_oc0 = offset_pose(target, T_star, sc.start.translation, sc.start.rpy_deg)
    intr = Intrinsics.from_fovy(*sc.camera.resolution, sc.camera.fovy_deg)
    for key, T in (("desired", T_star), ("start", T_oc0)):
        if T is not None and not _in_view(intr, target, T):
            raise InputError(
                f"{source}: {key}: expected a pose with the whole target in view, "
                f"got camera at {np.round(T.translation, 3).tolist()} m (target frame)"
            )
    robot = None
    if sc.backend == "mujoco":
        robot = _robot(sc)
        from legvs.robot import Arm
        from legvs.sim.scene import mount_pose

        try:
            arm = Arm(robot, sc.camera.hand_eye.se3(), mount_pose())
        except UnreachableError:
            raise
        except InputError as exc:  # unknown URDF or tool frame, wrong q_home length
            raise InputError(f"{source}: {exc}") from None
        T_wo = sc.target.pose.se3()
        try:
            q_star = arm.inverse_kinematics(T_wo * T_star)
        except UnreachableError as exc:
            raise UnreachableError(f"{source}: desired.{exc}") from None
        if T_oc0 is not None:
            try:
                arm.inverse_kinematics(T_wo * T_oc0, seeds=[q_star, arm.q_home])
            except UnreachableError as exc:
                raise UnreachableError(f"{source}: start.{exc}") from None
        elif len(sc.start.joints) != arm.model.nq or not arm.within_limits(sc.start.joints):
            raise InputError(
                f"{source}: start.joints: expected {arm.model.nq} angles inside "
                f"the joint limits, got {list(sc.start.joints)}"
            )
    features = make_feature_set(sc.features.set, sc.features.options)
    return Prepared(sc, features, target, law, config, T_star, T_oc0, intr, robot)


# -- running --------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunResult:
    """A finished run and where it was written."""

    trajectory: Trajectory
    directory: Path
    summary: dict[str, object]
    joint_limits: tuple[np.ndarray, np.ndarray] | None


def default_directory(sc: Scenario) -> Path:
    """``runs/<scenario>-<features>-<timestamp>/`` (or the scenario's output.directory)."""
    if sc.output.directory:
        return Path(sc.output.directory)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{sc.name}-{sc.features.set}-{stamp}"


def simulate(
    prep: Prepared,
    on_iteration: Callable[[int, Observation], None] | None = None,
    sinks: Sequence[Callable[[EyeInHand], FrameSink]] = (),
) -> tuple[Trajectory, tuple[np.ndarray, np.ndarray] | None]:
    """Run a prepared scenario; returns the trajectory and the arm's joint limits (or None).

    ``sinks`` make the frame sinks of an arm run (video recorder, viewer) once its simulation
    exists; each receives every iteration and is closed, in reverse order, however the run
    ends. The free-flying camera renders nothing and ignores them.
    """
    sc = prep.scenario
    if sc.backend == "kinematic":
        tr = simulate_kinematic(
            prep.features,
            prep.target,
            prep.T_oc0,
            prep.law,
            prep.config,
            prep.intrinsics,
            sc.desired.depth,
            sc.noise.pixel_sigma,
            sc.noise.seed,
            prep.T_oc_star,
            on_iteration,
        )
        return tr, None
    from legvs.sim.mujoco import make_eye_in_hand
    from legvs.sim.scene import ArmDynamics, CameraModel, TargetModel
    from legvs.vision import VisionConfig

    r = sc.robot
    camera = CameraModel(*sc.camera.resolution, sc.camera.fovy_deg, sc.camera.hand_eye.se3())
    tm = TargetModel(prep.target, sc.target.pose.se3(), sc.target.dot_radius)
    sim = make_eye_in_hand(
        prep.robot,
        camera,
        tm,
        prep.features.moment_order(),
        ArmDynamics(r.armature, r.damping, r.gravity_compensation, r.kv_scale, r.timestep),
        VisionConfig(frame_noise=sc.noise.frame_sigma, centroid_noise_px=sc.noise.pixel_sigma),
        r.mode,
        sc.noise.seed,
    )
    opened: list[FrameSink] = []

    def step(k: int, obs: Observation) -> None:
        if on_iteration is not None:
            on_iteration(k, obs)
        for sink in opened:
            sink.add(k, obs)

    try:
        for make in sinks:
            opened.append(make(sim))
        start = prep.T_oc0 if prep.T_oc0 is not None else np.array(sc.start.joints)
        try:
            tr = simulate_arm(
                prep.features, sim, prep.T_oc_star, start, prep.law, prep.config, step
            )
        except TargetLost as exc:  # not even the goal image could be segmented
            raise InputError(
                f"desired: expected the target segmented at the desired pose, got: {exc}"
            ) from None
        return tr, (sim.arm.lower, sim.arm.upper)
    finally:
        try:
            for sink in reversed(opened):
                sink.close()
        finally:
            sim.close()


def execute(
    prep: Prepared,
    directory: Path,
    progress: Callable[[int, int, float], None] | None = None,
    video: bool = False,
    sinks: Sequence[Callable[[EyeInHand], FrameSink]] = (),
) -> RunResult:
    """Run a prepared scenario and write its outputs into ``directory``.

    ``video`` adds the MP4 recorder to ``sinks`` (see :func:`simulate`).
    """
    directory.mkdir(parents=True, exist_ok=True)

    def on_iteration(k: int, obs: Observation) -> None:
        if progress is not None:
            progress(k, prep.config.max_iterations, 0.0)

    factories = list(sinks)
    if video and prep.scenario.backend == "mujoco":
        from legvs.video import Recorder

        def recorder(sim: EyeInHand) -> FrameSink:
            return Recorder(sim, directory, prep.scenario.camera.rate_hz)

        factories.append(recorder)
    tr, limits = simulate(prep, on_iteration, factories)
    summary = write_outputs(prep.scenario, tr, directory, limits)
    return RunResult(tr, directory, summary, limits)


def write_outputs(
    sc: Scenario,
    tr: Trajectory,
    directory: Path,
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, object]:
    """``summary.json``, ``trajectory.npz``, ``trajectory.csv``, ``scenario.yaml``, plots."""
    directory.mkdir(parents=True, exist_ok=True)
    summary = {
        "scenario": sc.name,
        "features": sc.features.set,
        "backend": sc.backend,
        **tr.summary(),
    }
    (directory / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (directory / "scenario.yaml").write_text(yaml.safe_dump(to_mapping(sc), sort_keys=False))
    extra = dict(tr.extra)
    if joint_limits is not None:
        extra["q_lower"], extra["q_upper"] = joint_limits
    dataclasses.replace(tr, extra=extra).save_npz(str(directory / "trajectory.npz"))
    with (directory / "trajectory.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "t_s",
                "error_norm",
                *[f"e_{n}" for n in tr.names],
                "vx_m_s",
                "vy_m_s",
                "vz_m_s",
                "wx_rad_s",
                "wy_rad_s",
                "wz_rad_s",
                "translation_error_m",
                "rotation_error_deg",
                "condition",
            ]
        )
        for k in range(tr.iterations):
            w.writerow(
                [
                    f"{tr.t[k]:.6g}",
                    f"{np.linalg.norm(tr.error[k]):.6g}",
                    *(f"{x:.6g}" for x in tr.error[k]),
                    *(f"{x:.6g}" for x in tr.v_c[k]),
                    f"{tr.translation_error[k]:.6g}",
                    f"{tr.rotation_error[k]:.6g}",
                    f"{tr.condition[k]:.6g}",
                ]
            )
    if sc.output.plots and tr.iterations:
        from legvs.plots import plot_run

        plot_run(
            tr, directory / "run", f"{sc.name}: {sc.features.set} ({sc.backend})", joint_limits
        )
    return summary
