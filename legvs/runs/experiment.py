"""From a :class:`~legvs.scenario.spec.Scenario` to a recorded run on disk.

Data flows one way: :func:`prepare` reads the scenario once and returns a complete,
immutable :class:`Experiment` (target, feature set, servo law, loop settings, the
backend's plan with its placements resolved and checked, outputs); :func:`simulate` runs
it without going back to the scenario; :func:`execute` runs it and always writes its
outputs, even when the run is interrupted or fails midway (:func:`write_outputs`).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Protocol

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.control.law import AdaptiveGain, ServoLaw
from legvs.control.visibility import VisibilityGuard
from legvs.core.geometry import project, transform_points
from legvs.errors import InputError, TargetLost
from legvs.features.base import FeatureSet
from legvs.features.registry import format_feature_spec, make_feature_set
from legvs.loop.runner import RunConfig, servo_run, teach
from legvs.loop.trajectory import Trajectory
from legvs.robot.assets import RobotDescription, robot_description
from legvs.runs import preflight
from legvs.scenario.camera import camera_geometry, camera_intrinsics
from legvs.scenario.spec import Scenario, to_mapping
from legvs.sim.base import Backend, BackendPlan, backend_planner
from legvs.sim.models import ArmDynamics, CameraModel, NoiseModel, TargetModel, World
from legvs.sim.observation import Observation
from legvs.targets import TARGETS, Target, offset_pose, target_kind
from legvs.targets.poses import desired_pose


class FrameSink(Protocol):
    """Receives each iteration of a run (video recorder, interactive viewer)."""

    def add(self, k: int, obs: Observation) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class Outputs:
    """What a run writes.

    Attributes:
        directory: Output folder, or None for ``runs/<name>-<features>-<time>/``.
        plots: PNG and PDF figures.
        video: MP4 videos of a rendering backend.
        fps: Frame rate of the videos [Hz] (the camera rate: real time).
    """

    directory: Path | None
    plots: bool
    video: bool
    fps: float


@dataclass(frozen=True)
class Experiment:
    """A scenario's runtime objects, complete and checked (nothing is simulated yet).

    Attributes:
        scenario: The validated scenario (recorded as ``scenario.yaml``).
        name: Name in outputs; backend: the backend's name; feature_spec: the set's name
            with its options (``geometric:invariants=pxpy``).
        features: The (unbound) feature set.
        target: The target geometry (object frame).
        plan: The backend's plan: goal and start placements, resolved once.
        law, config: Servo law and loop settings.
        T_oc_star, T_oc0: Desired and start camera poses in the target frame
            (``T_oc0`` is None when the start is a joint configuration).
        outputs: What the run writes.
    """

    scenario: Scenario
    name: str
    backend: str
    feature_spec: str
    features: FeatureSet
    target: Target
    plan: BackendPlan
    law: ServoLaw
    config: RunConfig
    T_oc_star: pin.SE3
    T_oc0: pin.SE3 | None
    outputs: Outputs


def _robot(sc: Scenario) -> RobotDescription:
    r = sc.robot
    desc = robot_description(r.name)
    if r.urdf is not None:  # any other example-robot-data arm: its own chain, gains by rule
        desc = RobotDescription("custom", r.urdf, r.tool_frame or "", None, None)
    if r.q_home is not None:
        desc = dataclasses.replace(desc, q_home=r.q_home)
    return desc


def in_view(world: World, T_oc: pin.SE3) -> bool:
    """True when the camera at ``T_oc`` (target frame) sees every point of the target (a
    scene: when the image centre sees its poster)."""
    target = world.target.target
    if target.fills_view:
        return preflight.sees_poster(target, world.camera.intrinsics, T_oc)
    p = transform_points(T_oc.inverse(), target.points_3d)
    return bool(np.all(p[:, 2] > 1e-3)) and world.camera.intrinsics.in_view(project(p))


def _check_in_view(world: World, T_oc: pin.SE3, key: str, source: str) -> None:
    target = world.target.target
    if target.fills_view and key == "desired":  # a scene's goal image is all poster
        try:
            preflight.check_covers(target, world.camera.intrinsics, T_oc)
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from None
    elif not in_view(world, T_oc):
        what = (
            "whose image centre sees the poster"
            if target.fills_view
            else "with the whole target in view"
        )
        raise InputError(
            f"{source}: {key}: expected a pose {what}, got camera at "
            f"{np.round(T_oc.translation, 3).tolist()} m (target frame)"
        )


def _plan(
    backend: str,
    world: World,
    T_oc_star: pin.SE3,
    start: pin.SE3 | npt.ArrayLike,
    settings: object,
    source: str,
) -> BackendPlan:
    for key, T in (("desired", T_oc_star), ("start", start)):
        if isinstance(T, pin.SE3):
            _check_in_view(world, T, key, source)
    try:
        return backend_planner(backend)(world, T_oc_star, start, settings)
    except InputError as exc:  # unreachable pose, bad joints, unknown tool frame...
        raise type(exc)(f"{source}: {exc}") from None


def prepare(sc: Scenario, source: str = "<scenario>") -> Experiment:
    """Build and check everything a run needs; nothing is simulated.

    Raises:
        InputError: ``"<source>: key.path: ..."`` for an unreachable or out-of-view pose.
    """
    t = sc.target
    pts = t.points if t.shape == "custom" else TARGETS.get(t.shape)  # None: a curve or image
    try:
        target = target_kind(t.kind).from_spec(pts, t)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    c = sc.control
    gain = (
        c.gain if isinstance(c.gain, float) else AdaptiveGain(c.gain.l0, c.gain.linf, c.gain.slope)
    )
    law = ServoLaw(
        gain,
        c.interaction,
        c.pseudo_inverse,
        c.damping,
        max_linear=c.max_linear,
        max_angular=c.max_angular,
        damping_schedule=c.damping_schedule,
        visibility=(
            None
            if c.visibility_margin is None
            else VisibilityGuard(c.visibility_margin, c.visibility_backoff)
        ),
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
        c.floor_factor,
        None if c.settle_time is None else max(1, math.ceil(c.settle_time * sc.camera.rate_hz)),
        c.stall_window,
        c.stall_change,
        *c.near_goal_tol,
    )
    try:  # the goal is placed from the target's centroid: its moments must exist
        T_star = offset_pose(
            target,
            desired_pose(target, sc.desired.depth),
            sc.desired.translation,
            sc.desired.rpy_deg,
        )
    except InputError as exc:
        raise InputError(f"{source}: target.points: {exc}") from None
    T_oc0 = None
    if sc.start.joints is None:
        T_oc0 = offset_pose(target, T_star, sc.start.translation, sc.start.rpy_deg)
    calibrated = camera_intrinsics(sc.camera) if sc.camera.calibration else None
    if calibrated is None or sc.backend == "mujoco":  # MuJoCo renders centred pinholes only
        w, h, fovy = camera_geometry(sc.camera)
    else:
        w, h = calibrated.width, calibrated.height
        fovy = math.degrees(2.0 * math.atan(h / (2.0 * calibrated.py)))
    camera = CameraModel(w, h, fovy, sc.camera.hand_eye.se3(), calibrated)
    view = camera.intrinsics
    supersample = sc.camera.supersample
    if supersample is None:  # from the target's finest detail at the goal
        supersample = target.supersample(sc.desired.depth / view.py)
    camera = dataclasses.replace(camera, supersample=supersample)
    try:
        target = target.for_camera(view, sc.desired.depth)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    margin = sc.target.plate_margin
    if sc.backend == "mujoco":  # the plate covers what the camera sees, or is refused
        if margin is None:
            poses = [T_star] if T_oc0 is None else [T_star, T_oc0]
            needed = preflight.plate_margin_needed(target, view, poses)
            margin = max(needed, TargetModel.plate_margin)
        else:  # the goal image must not show the plate's edge (the goal is taught from it)
            needed = preflight.plate_margin_needed(target, view, [T_star])
            try:
                if not target.fills_view:  # a scene's goal view is all poster
                    preflight.check_plate(target, margin, needed)
            except InputError as exc:
                raise InputError(f"{source}: {exc}") from None
    margin = TargetModel.plate_margin if margin is None else margin
    world = World(
        camera,
        TargetModel(target, sc.target.pose.se3(), margin),
        NoiseModel(sc.noise.pixel_sigma, sc.noise.frame_sigma, sc.noise.seed, sc.noise.lighting),
    )
    settings = None
    if sc.backend == "mujoco":
        from legvs.sim.arm import ArmSettings

        r = sc.robot
        try:
            settings = ArmSettings(
                _robot(sc),
                ArmDynamics(r.armature, r.damping, r.gravity_compensation, r.kv_scale, r.timestep),
                r.mode,
                sc.vision.threshold,
                sc.vision.centroid,
                sc.vision.roi,
            )
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from None
    start = T_oc0 if T_oc0 is not None else np.array(sc.start.joints)
    plan = _plan(sc.backend, world, T_star, start, settings, source)
    features = make_feature_set(sc.features.set, sc.features.options)
    try:  # what the run would fail on once started (legvs validate catches it too)
        preflight.check_target(target, plan.renders)
        preflight.check_goal(features, target, T_star)
        preflight.check_visibility(c.visibility_margin, target, T_star, camera.intrinsics)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    o = sc.output
    outputs = Outputs(
        Path(o.directory) if o.directory else None, o.plots, o.video, sc.camera.rate_hz
    )
    spec = format_feature_spec(sc.features.set, sc.features.options)
    return Experiment(
        sc, sc.name, sc.backend, spec, features, target, plan, law, config, T_star, T_oc0,
        outputs,
    )  # fmt: skip


def replan_start(exp: Experiment, T_oc0: pin.SE3) -> Experiment:
    """The same experiment from another start pose (target frame), checked like ``prepare``.

    Raises:
        InputError: the start is out of view or unreachable.
    """
    p = exp.plan
    plan = _plan(exp.backend, p.world, exp.T_oc_star, T_oc0, p.settings, "start")
    return dataclasses.replace(exp, plan=plan, T_oc0=T_oc0)


# -- running --------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunResult:
    """A finished run and where it was written."""

    trajectory: Trajectory
    directory: Path
    summary: dict[str, object]
    joint_limits: tuple[np.ndarray, np.ndarray] | None


def default_directory(exp: Experiment) -> Path:
    """``runs/<scenario>-<features>-<timestamp>/`` (or the scenario's output.directory)."""
    if exp.outputs.directory is not None:
        return exp.outputs.directory
    from legvs.records.files import folder_name

    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / folder_name(f"{exp.name}-{exp.feature_spec}-{stamp}")


def simulate(
    exp: Experiment,
    on_iteration: Callable[[int, Observation], None] | None = None,
    sinks: Sequence[Callable[[Backend], FrameSink]] = (),
) -> Trajectory:
    """Run a prepared experiment; returns its trajectory.

    ``sinks`` make the frame sinks of the run (video recorder, viewer) once its backend
    exists; each receives every iteration and is closed, in reverse order, however the run
    ends, and the backend is closed after them (with interrupts held: an interrupt during
    the closing is the end of a finished run, and does not lose its record).
    """
    from legvs.records import signals
    from legvs.records.signals import deferred

    backend = exp.plan.build(exp.features.moment_order())
    opened: list[FrameSink] = []

    def step(k: int, obs: Observation) -> None:
        if on_iteration is not None:
            on_iteration(k, obs)
        for sink in opened:
            sink.add(k, obs)

    try:
        for make in sinks:
            opened.append(make(backend))
        try:
            goal = teach(backend, exp.features, exp.plan.goal)
        except TargetLost as exc:  # not even the goal image could be measured
            raise InputError(
                f"desired: expected the target measured at the desired pose, got: {exc}"
            ) from None
        before = signals.received()
        tr = servo_run(backend, goal, exp.law, exp.config, exp.plan.goal, exp.plan.start, step)
        if tr.status == "failed" and signals.received() > before:
            # an interrupt that landed in compiled code, which raised "SystemError: ...
            # returned a result with an exception set" instead of KeyboardInterrupt
            tr = dataclasses.replace(tr, status="interrupted", message="interrupted by the user")
    finally:
        with contextlib.suppress(KeyboardInterrupt), deferred():  # closing is not cut short
            try:
                for sink in reversed(opened):
                    sink.close()
            finally:
                backend.close()
    return tr


def execute(
    exp: Experiment,
    directory: str | Path,
    progress: Callable[[int, int, float], None] | None = None,
    video: bool = False,
    sinks: Sequence[Callable[[Backend], FrameSink]] = (),
) -> RunResult:
    """Run a prepared experiment and write its outputs into ``directory``.

    ``video`` (or the experiment's ``outputs.video``) adds the MP4 recorder to ``sinks``
    when the backend renders (see :func:`simulate`). The folder is held by this process
    alone while the run lasts (:class:`~legvs.records.files.FolderLock`), and an interrupt
    (Ctrl-C, SIGTERM) before the first iteration still leaves a record: ``summary.json``
    with status ``interrupted`` and no iteration.

    Raises:
        InputError: the folder cannot be written, or another process is writing it.
        legvs.records.signals.Interrupted: an interrupt cut the plots short (the record is written
            and ``summary.json`` lists ``"incomplete": ["plots"]``).
    """
    from legvs.records import signals
    from legvs.records.files import FolderLock

    directory = Path(directory)

    def on_iteration(k: int, obs: Observation) -> None:
        if progress is not None:
            progress(k, exp.config.max_iterations, 0.0)

    with FolderLock(directory, "run folder"):  # and of no other kind of record
        factories = list(sinks)
        if (video or exp.outputs.video) and exp.plan.renders:
            from legvs.output.video import Recorder

            def recorder(backend: Backend) -> FrameSink:
                return Recorder(backend, directory, exp.outputs.fps)

            factories.append(recorder)
        before = signals.received()
        try:
            tr = simulate(exp, on_iteration, factories)
        except KeyboardInterrupt:  # while the backend starts or the goal is taught
            tr = empty_trajectory("interrupted", "interrupted during start-up (nothing ran)")
        except Exception:
            if signals.received() == before:
                raise
            # the interrupt landed in compiled code, which raised something else instead
            tr = empty_trajectory("interrupted", "interrupted during start-up (nothing ran)")
        limits = exp.plan.joint_limits
        summary = write_outputs(exp, tr, directory)
    return RunResult(tr, directory, summary, limits)


def empty_trajectory(status: str, message: str) -> Trajectory:
    """The record of a run that stopped before its first iteration."""
    z = np.zeros
    return Trajectory(
        (), z(0), z((0, 6)), z(0), z((0, 0)), z((0, 0)), z((0, 6)), z((0, 4, 4)), z((0, 0, 2)),
        z(0), z(0), z(0), status, message,
    )  # fmt: skip


def write_outputs(exp: Experiment, tr: Trajectory, directory: Path) -> dict[str, object]:
    """The record of an experiment's run (:func:`write_record`), by :func:`execute`, which
    holds the folder's lock already."""
    return _write_held(
        directory,
        tr,
        exp.scenario,
        exp.feature_spec,
        exp.backend,
        exp.plan.joint_limits,
        exp.outputs.plots,
    )


def write_record(
    directory: Path,
    tr: Trajectory,
    sc: Scenario,
    feature_spec: str,
    backend: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None,
    plots: bool = True,
) -> dict[str, object]:
    """``trajectory.npz``, ``trajectory.csv``, ``scenario.yaml``, plots, then ``summary.json``.

    Args:
        directory: Output folder (created).
        tr: The record.
        sc: The scenario, written resolved as ``scenario.yaml``.
        feature_spec, backend: Named in the summary.
        joint_limits: An arm's ``(lower, upper)`` [rad] (plots, npz), or None.
        plots: Write ``run.png`` and ``run.pdf``.

    The folder is held (:class:`~legvs.records.files.FolderLock`: one writer, and no other
    kind of record there) while it is written, so ``Servo.save`` is refused as ``legvs run``
    is. Every file is written atomically (:mod:`legvs.records.files`), the record (all but the
    plots) with interrupts held (:func:`legvs.records.signals.deferred`); an earlier
    ``summary.json`` is removed first and the new one written last: a folder without it is
    a run that was cut short while writing (killed, or a full disk: then ``InputError``).
    An interrupt during the plots skips the remaining ones; ``summary.json`` then says
    ``"incomplete": ["plots"]`` and :class:`~legvs.records.signals.Interrupted` is raised.
    """
    from legvs.records import files as records

    with records.FolderLock(directory, "run folder"):
        return _write_held(directory, tr, sc, feature_spec, backend, joint_limits, plots)


def _write_held(
    directory: Path,
    tr: Trajectory,
    sc: Scenario,
    feature_spec: str,
    backend: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None,
    plots: bool,
) -> dict[str, object]:
    """:func:`write_record` in a folder whose lock the caller holds."""
    try:
        return _write_record(directory, tr, sc, feature_spec, backend, joint_limits, plots)
    except OSError as exc:  # a full disk, a folder made read-only meanwhile
        raise InputError(
            f"{directory}: expected a writable run folder, got {exc.strerror or exc}; the "
            "record is incomplete (no summary.json)"
        ) from None


def _write_record(
    directory: Path,
    tr: Trajectory,
    sc: Scenario,
    feature_spec: str,
    backend: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None,
    plots: bool,
) -> dict[str, object]:
    import yaml

    from legvs.records import files as records
    from legvs.records.signals import Interrupted, deferred

    # The old summary goes first: a rewrite cut short (a full disk, a kill) must not leave
    # an old summary.json beside new files, a folder that would look complete.
    records.remove(directory / "summary.json")
    summary: dict[str, object] = {
        "scenario": sc.name,
        "features": feature_spec,
        "backend": backend,
        **tr.summary(),
    }
    with deferred():
        records.write_text(
            directory / "scenario.yaml", yaml.safe_dump(to_mapping(sc), sort_keys=False)
        )
        extra = dict(tr.extra)
        if joint_limits is not None:
            extra["q_lower"], extra["q_upper"] = joint_limits
        with records.replacing(directory / "trajectory.npz") as tmp:
            dataclasses.replace(tr, extra=extra).save_npz(str(tmp))
        with records.atomic_open(directory / "trajectory.csv", newline="") as fh:
            _write_trajectory_csv(fh, tr)
    cut = False
    if plots and tr.iterations:
        from legvs.output.plots import plot_run

        try:
            plot_run(
                tr,
                directory / "run",
                f"{sc.name}: {feature_spec} ({backend})",
                joint_limits,
            )
        except KeyboardInterrupt:
            cut = True
            summary["incomplete"] = ["plots"]
    with deferred():
        records.write_json(directory / "summary.json", summary)
    if cut:
        raise Interrupted(f"while plotting; {directory}/ holds the record without its plots")
    return summary


def _write_trajectory_csv(fh: IO[str], tr: Trajectory) -> None:
    """One row per iteration; a column per feature error unless the set has more than
    :data:`~legvs.loop.runner.RECORD_L_MAX` features (pixels: ``trajectory.npz`` has them)."""
    from legvs.loop.runner import RECORD_L_MAX

    each = len(tr.names) <= RECORD_L_MAX
    w = csv.writer(fh)
    w.writerow(
        [
            "t_s",
            "error_norm",
            *[f"e_{n}" for n in (tr.names if each else ())],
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
                *(f"{x:.6g}" for x in (tr.error[k] if each else ())),
                *(f"{x:.6g}" for x in tr.v_c[k]),
                f"{tr.translation_error[k]:.6g}",
                f"{tr.rotation_error[k]:.6g}",
                f"{tr.condition[k]:.6g}",
            ]
        )
