"""From a :class:`~legvs.scenario.spec.Scenario` to a checked :class:`Experiment`.

:func:`prepare` reads the scenario once and returns a complete, immutable
:class:`Experiment` (target, feature set, servo law, loop settings, the backend's plan with
its placements resolved and checked, outputs); nothing is simulated. The run
(:mod:`legvs.runs.execute`) and its record (:mod:`legvs.runs.record`) never go back to the
scenario.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.control.law import AdaptiveGain, ServoLaw
from legvs.control.visibility import VisibilityGuard
from legvs.errors import InputError
from legvs.features.base import FeatureSet
from legvs.features.registry import format_feature_spec, make_feature_set
from legvs.loop.runner import RunConfig
from legvs.runs import preflight
from legvs.scenario.camera import camera_geometry, camera_intrinsics
from legvs.scenario.spec import ControlSpec, Scenario
from legvs.sim.base import BackendPlan, backend_plan
from legvs.sim.models import CameraModel, NoiseModel, TargetModel, World
from legvs.targets import Target, offset_pose, target_kind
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


@contextlib.contextmanager
def _naming(source: str) -> Iterator[None]:
    """Input errors raised inside, prefixed with ``source`` (the scenario file)."""
    try:
        yield
    except InputError as exc:
        raise type(exc)(f"{source}: {exc}") from None


def prepare(sc: Scenario, source: str = "<scenario>") -> Experiment:
    """Build and check everything a run needs; nothing is simulated.

    Raises:
        InputError: ``"<source>: key.path: ..."`` for an unreachable or out-of-view pose.
    """
    law, config = servo_law(sc.control), run_config(sc)
    with _naming(source):
        backend = backend_plan(sc.backend)
        target = target_kind(sc.target.kind).from_spec(sc.target)
        T_star, T_oc0 = _poses(sc, target)
        camera = _camera(sc, backend, target)
        target = target.for_camera(camera.intrinsics, sc.desired.depth)
        margin = _plate_margin(sc.target.plate_margin, backend, target, camera, T_star, T_oc0)
        n = sc.noise
        world = World(
            camera,
            TargetModel(target, sc.target.pose.se3(), margin),
            NoiseModel(n.pixel_sigma, n.frame_sigma, n.seed, n.lighting),
        )
        start = T_oc0 if T_oc0 is not None else np.array(sc.start.joints)
        plan = _plan(backend, world, T_star, start, backend.settings_of(sc))
        features = make_feature_set(sc.features.set, sc.features.options)
        visibility = sc.control.visibility_margin
        preflight.check_run(features, target, plan.renders, T_star, camera.intrinsics, visibility)
    o = sc.output
    outputs = Outputs(
        Path(o.directory) if o.directory else None, o.plots, o.video, sc.camera.rate_hz
    )
    spec = format_feature_spec(sc.features.set, sc.features.options)
    return Experiment(
        sc, sc.name, sc.backend, spec, features, target, plan, law, config, T_star, T_oc0,
        outputs,
    )  # fmt: skip


def servo_law(c: ControlSpec) -> ServoLaw:
    """The servo law of a scenario's ``control`` section."""
    gain = (
        c.gain if isinstance(c.gain, float) else AdaptiveGain(c.gain.l0, c.gain.linf, c.gain.slope)
    )
    return ServoLaw(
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


def run_config(sc: Scenario) -> RunConfig:
    """The loop settings of a scenario (``control``, at ``camera.rate_hz``)."""
    c = sc.control
    return RunConfig(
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


def _poses(sc: Scenario, target: Target) -> tuple[pin.SE3, pin.SE3 | None]:
    """The desired camera pose and the start pose (None for a start in joint angles), in
    the target frame."""
    try:  # the goal is placed from the target's centroid: its moments must exist
        T_star = offset_pose(
            target,
            desired_pose(target, sc.desired.depth),
            sc.desired.translation,
            sc.desired.rpy_deg,
        )
    except InputError as exc:
        raise InputError(f"target.points: {exc}") from None
    if sc.start.joints is not None:
        return T_star, None
    return T_star, offset_pose(target, T_star, sc.start.translation, sc.start.rpy_deg)


def _camera(sc: Scenario, backend: type[BackendPlan], target: Target) -> CameraModel:
    """The camera: a calibrated one's intrinsics, or the centred pinhole a rendering backend
    draws; supersampled as the target's finest detail at the goal asks, unless set."""
    calibrated = camera_intrinsics(sc.camera) if sc.camera.calibration else None
    if calibrated is None or backend.renders:  # a renderer draws centred pinholes only
        w, h, fovy = camera_geometry(sc.camera)
    else:
        w, h = calibrated.width, calibrated.height
        fovy = math.degrees(2.0 * math.atan(h / (2.0 * calibrated.py)))
    camera = CameraModel(w, h, fovy, sc.camera.hand_eye.se3(), calibrated)
    supersample = sc.camera.supersample
    if supersample is None:  # from the target's finest detail at the goal
        supersample = target.supersample(sc.desired.depth / camera.intrinsics.py)
    return dataclasses.replace(camera, supersample=supersample)


def _plate_margin(
    margin: float | None,
    backend: type[BackendPlan],
    target: Target,
    camera: CameraModel,
    T_star: pin.SE3,
    T_oc0: pin.SE3 | None,
) -> float:
    """The plate margin [m]: for a rendering backend, ``margin`` (checked by the kind
    against the goal view, which the goal is taught from) or, None, sized to cover the goal
    and start views; otherwise ``margin`` or the default."""
    if backend.renders:  # the plate covers what the camera sees, or is refused
        view = camera.intrinsics
        if margin is None:
            poses = [T_star] if T_oc0 is None else [T_star, T_oc0]
            return max(preflight.plate_margin_needed(target, view, poses), TargetModel.plate_margin)
        target.check_plate(margin, preflight.plate_margin_needed(target, view, [T_star]))
    return TargetModel.plate_margin if margin is None else margin


def _plan(
    backend: type[BackendPlan],
    world: World,
    T_oc_star: pin.SE3,
    start: pin.SE3 | npt.ArrayLike,
    settings: object,
) -> BackendPlan:
    """The backend's plan, once the target's kind has checked the goal and start views."""
    view = world.camera.intrinsics
    for key, T in (("desired", T_oc_star), ("start", start)):
        if isinstance(T, pin.SE3):
            world.target.target.check_view(view, T, key, goal=key == "desired")
    return backend.resolve(world, T_oc_star, start, settings)


def replan_start(exp: Experiment, T_oc0: pin.SE3) -> Experiment:
    """The same experiment from another start pose (target frame), checked like ``prepare``.

    Raises:
        InputError: the start is out of view or unreachable.
    """
    p = exp.plan
    with _naming("start"):
        plan = _plan(type(p), p.world, exp.T_oc_star, T_oc0, p.settings)
    return dataclasses.replace(exp, plan=plan, T_oc0=T_oc0)
