"""From a :class:`~legvs.scenario.spec.Scenario` to a checked :class:`Experiment`.

:func:`prepare` reads the scenario once and returns a complete, immutable
:class:`Experiment` (target, feature set, servo law, loop settings, the backend's plan with
its placements resolved and checked, outputs); nothing is simulated. The run
(:mod:`legvs.runs.execute`) and its record (:mod:`legvs.runs.record`) never go back to the
scenario.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.control.law import AdaptiveGain, ServoLaw
from legvs.control.visibility import VisibilityGuard
from legvs.core.geometry import project, transform_points
from legvs.errors import InputError
from legvs.features.base import FeatureSet
from legvs.features.registry import format_feature_spec, make_feature_set
from legvs.loop.runner import RunConfig
from legvs.robot.assets import RobotDescription, robot_description
from legvs.runs import preflight
from legvs.scenario.camera import camera_geometry, camera_intrinsics
from legvs.scenario.spec import Scenario
from legvs.sim.base import BackendPlan, backend_planner
from legvs.sim.models import ArmDynamics, CameraModel, NoiseModel, TargetModel, World
from legvs.targets import TARGETS, Target, offset_pose, target_kind
from legvs.targets.poses import desired_pose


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
