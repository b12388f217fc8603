"""A servo object for a real eye-in-hand loop: one frame in, one camera twist out.

A user's robot loop calls :meth:`Servo.step` once per camera frame::

    from legvs import Servo

    servo = Servo.from_scenario("my.yaml", calibration="cam.yaml")
    servo.teach(goal_frame)             # or keep the goal of the scenario's desired pose
    while servo.status in ("ready", "running"):
        v_c = servo.step(camera.read())  # (6,) twist of the camera, camera frame
        robot.send_camera_twist(v_c)     # docs/real-robot.md
    servo.save("runs/real-1")            # summary.json, trajectory.npz/.csv, plots

Each step measures the target in the frame with the target kind's own measurement, the one
the rendered arm uses (:meth:`legvs.targets.Target.measure`: dots, polygons with holes and
several components, curves, binary images and grey textures alike), through the
calibration's lens (undistorted points, or a frame remapped to the ideal pinhole), then
runs the one servo iteration of every loop (:class:`legvs.loop.step.ServoStep`): the bound
features at the plane ``1/Z = A x + B y + C`` (default: parallel at the desired depth,
``(0, 0, 1/Z*)``; pass ``plane=`` when a depth estimate is available), the visibility
guard, the scenario's servo law ``v_c = -lambda L^+ (s - s*)`` (gain, ``L^``,
pseudo-inverse, the velocity limits ``control.max_linear`` / ``max_angular``) and the
stopping rules of every loop: the feature tolerance (held ``control.settle_time``),
divergence, and the error no longer changing over ``control.stall_window`` time constants
(:func:`legvs.control.rules.stagnation`). On real frames ``|s - s*|`` levels off at the
frames' own jitter, far above ``feature_tol``: the servo then stops ``converged`` when
``|s - s*|`` is within ``control.floor_factor`` times that jitter, or the law still acts on
it as on noise (the features are at ``s*`` as well as the frames can tell), else
``stalled``: a local minimum (:mod:`legvs.loop.status`).

Frames: the twist ``v_c = (vx, vy, vz, wx, wy, wz)`` is the camera's velocity expressed in
the camera's vision frame (x right, y down, z forward along the optical axis) [m/s, rad/s].

The record of the run so far is a :class:`legvs.loop.trajectory.Trajectory` (the same record as
``legvs run``), written by :meth:`Servo.save` with :func:`legvs.runs.record.write_outputs`.
Camera poses are unknown to the servo: they are recorded when the caller passes ``T_wc``
(e.g. from the robot's forward kinematics), else NaN, and so are the pose errors.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from pathlib import Path
from typing import Protocol

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera.calibration import Calibration, load_calibration
from legvs.control.law import ServoLaw, interaction_estimate
from legvs.core.geometry import plane_parameters
from legvs.core.linalg import condition_numbers
from legvs.errors import InputError, TargetLost, check_numbers
from legvs.features.base import FeatureSet, FeatureValue
from legvs.loop.runner import RunConfig, desired_state, estimates
from legvs.loop.status import classify, law_reach, match_tolerance
from legvs.loop.step import STOPPING_ERRORS, Goal, as_pose, bind_goal, stop_status
from legvs.loop.trajectory import Trajectory
from legvs.scenario.camera import camera_intrinsics, read_calibration
from legvs.scenario.spec import Scenario
from legvs.sim.observation import Observation
from legvs.targets import Target
from legvs.vision.segment import Detection, VisionConfig, camera_frame


class StepSink(Protocol):
    """Sees each :meth:`Servo.step`: the twist sent, the frame's stamp [ns], whether the
    frame was measured (else :attr:`Servo.error` and :attr:`Servo.last` are the previous
    frame's), the frame, and the camera pose given (``(4, 4)``, NaN: none; None when the
    frame was not measured)."""

    def on_step(
        self,
        servo: Servo,
        v_c: np.ndarray,
        stamp_ns: int,
        measured: bool,
        frame: npt.ArrayLike,
        T_wc: np.ndarray | None,
    ) -> None: ...


#: Values of :attr:`Servo.status`.
SERVO_STATUSES: tuple[str, ...] = (
    "ready",
    "running",
    "converged",
    "stalled",
    "target_lost",
    "diverged",
)


def _plane(plane: npt.ArrayLike | None, default: np.ndarray, what: str = "plane") -> np.ndarray:
    if plane is None:
        return default
    try:
        p = np.asarray(plane, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{what}: expected (A, B, C) [1/m], got {type(plane).__name__}") from None
    if p.shape != (3,) or not np.all(np.isfinite(p)) or p[2] <= 0:
        raise InputError(f"{what}: expected (A, B, C) with C = 1/Z > 0 [1/m], got {p.tolist()}")
    return p


class Servo:
    """The image-moment servo of one scenario, for frames of a calibrated camera.

    Build it with :meth:`from_scenario`. Attributes after each :meth:`step`:
    :attr:`status` (one of :data:`SERVO_STATUSES`), :attr:`error` (``s - s*``, or None before
    the first measured frame), :attr:`message` (why the status), :attr:`last` (the latest
    :class:`FeatureValue`) and :attr:`measurement` (the latest
    :class:`~legvs.vision.segment.Detection`).

    Args:
        scenario: The validated scenario (target, features, control).
        calibration: The real camera.
        vision: How the target is segmented in a frame (threshold, dot centroids).
        goal: The desired features.
        law: The servo law; config: the loop settings (``dt``, tolerances, divergence).
        target: The target geometry (its kind measures the frames).
        T_oc_star: Desired camera pose in the target frame.
    """

    def __init__(
        self,
        scenario: Scenario,
        calibration: Calibration,
        vision: VisionConfig,
        goal: Goal,
        law: ServoLaw,
        config: RunConfig,
        target: Target,
        T_oc_star: pin.SE3,
    ) -> None:
        self.scenario = scenario
        self.calibration = calibration
        self.vision = vision
        self.goal = goal
        self.law = law
        self.config = config
        self.target = target
        self.T_oc_star = T_oc_star
        self._sinks: list[StepSink] = []
        self._steps = 0
        self.reset()

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_scenario(
        cls,
        path: str | Path,
        calibration: str | Path | Calibration | None = None,
        overrides: list[str] | tuple[str, ...] = (),
        centroid: str | None = None,
        vision: VisionConfig | None = None,
    ) -> Servo:
        """The servo of a scenario file for a calibrated camera.

        The goal is the scenario's desired pose (the target's exact geometry there) until
        :meth:`teach` replaces it by a goal image. The desired pose need not fit the real
        camera's view: ``s*`` and ``L*`` are exact either way (a warning says so).

        Args:
            path: Scenario YAML file (its target, desired pose, features and control).
            calibration: Calibration file or object; default the scenario's
                ``camera.calibration``, else the pinhole of ``camera.resolution`` and
                ``camera.fovy_deg``.
            overrides: ``key.path=value`` scenario overrides.
            centroid: ``weighted`` (grey-level) or ``binary`` dot centroids (default: the
                scenario's ``vision.centroid``, as ``legvs run``).
            vision: Segmentation settings (default: the scenario's ``vision`` section).

        Raises:
            InputError: a bad scenario or calibration file (named, with the key).
        """
        from legvs.runs import build
        from legvs.scenario import spec

        sc = spec.load(path, list(overrides))
        if isinstance(calibration, Calibration):
            cal = calibration
        elif calibration is not None:
            cal = load_calibration(calibration)
        elif sc.camera.calibration is not None:
            cal = read_calibration(sc.camera.calibration)
        else:
            cal = Calibration.from_intrinsics(camera_intrinsics(sc.camera))
        if vision is None:
            vision = VisionConfig(threshold=sc.vision.threshold, centroid=sc.vision.centroid)
        if centroid is not None:
            vision = dataclasses.replace(vision, centroid=centroid)
        # The desired pose needs no robot: prepare it as a free-flying camera.
        prep = build.prepare(dataclasses.replace(sc, backend="kinematic"), str(path))
        goal = goal_at_pose(prep.features, prep.target, prep.T_oc_star, cal, str(path))
        return cls(sc, cal, vision, goal, prep.law, prep.config, prep.target, prep.T_oc_star)

    # -- goal ----------------------------------------------------------------------------
    @property
    def default_plane(self) -> np.ndarray:
        """``(0, 0, 1/Z*)``: the target parallel at the scenario's desired depth [1/m]."""
        return np.array([0.0, 0.0, 1.0 / self.scenario.desired.depth])

    def teach(self, frame: npt.ArrayLike, plane: npt.ArrayLike | None = None) -> Goal:
        """Take the goal from an image of the target seen from the desired pose.

        ``Z*`` is ``1/C`` of the goal's plane (default :attr:`default_plane`).
        Resets the record.

        Raises:
            TargetLost: when the target is not found in the goal image.
        """
        plane_star = _plane(plane, self.default_plane, "teach plane")
        m = self.measure(frame, "goal image")
        unbound = dataclasses.replace(self.goal.features, z_star=None, a_star=None)
        self.goal = bind_goal(unbound, Observation(m.xy, plane_star, m.moments), None, "image")
        self.reset()
        return self.goal

    def reset(self) -> None:
        """Forget the record and the status (keep the goal)."""
        self.status = "ready"
        self.message = "no frame yet"
        self.error: np.ndarray | None = None
        self.last: FeatureValue | None = None
        self.measurement: Detection | None = None
        self._rows: dict[str, list[np.ndarray]] = {
            k: [] for k in ("t", "s", "e", "v", "T", "xy", "L")
        }
        self._step = self.config.servo_step(self.goal, self.law, self.calibration.intrinsics())
        self._jitter = 0.0
        self._wall0 = time.perf_counter()

    # -- measuring -----------------------------------------------------------------------
    def measure(self, frame: npt.ArrayLike, what: str = "frame") -> Detection:
        """The target in ``frame``: image points, undistorted coordinates and moments.

        The target kind's own measurement (:meth:`legvs.targets.Target.measure`), through
        the calibration's lens.

        Args:
            frame: ``(H, W, 3)`` RGB or ``(H, W)`` grey uint8 image of the calibrated size
                (or an integer multiple of it: a supersampled render, area-averaged first).
            what: How to name the frame in an error message.

        Raises:
            InputError: a frame that is not an image, or of another size.
            TargetLost: when the target is not found.
        """
        img = camera_frame(frame, what)
        self.calibration.check_frame(img.shape, what)
        order = self.goal.features.moment_order()
        intr = self.calibration.intrinsics()
        return self.target.measure(img, intr, order, self.vision, None, lens=self.calibration)

    def evaluate(
        self, frame: npt.ArrayLike, plane: npt.ArrayLike | None = None
    ) -> tuple[Detection, FeatureValue]:
        """Measure the target in ``frame`` and evaluate the features and ``L`` at ``plane``.

        Raises:
            TargetLost: when the target is not found; DegenerateError: features undefined.
        """
        m = self.measure(frame)
        fv = self.goal.features.evaluate(m.moments, _plane(plane, self.default_plane))
        return m, fv

    def attach(self, sink: StepSink) -> None:
        """Show every later :meth:`step` to ``sink`` (a bag recorder, a Rerun recording)."""
        self._sinks.append(sink)

    def step(
        self,
        frame: npt.ArrayLike,
        plane: npt.ArrayLike | None = None,
        T_wc: pin.SE3 | npt.ArrayLike | None = None,
        t: float | None = None,
        stamp_ns: int | None = None,
    ) -> np.ndarray:
        """One servo iteration (:meth:`_iterate`, see there), shown to the attached sinks.

        ``stamp_ns`` is the frame's capture stamp [ns] the sinks see (a ROS header's
        stamp; default ``t``, else the step's index times the scenario's period).
        """
        rows = len(self._rows["t"])
        v_c = self._iterate(frame, plane, T_wc, t)
        if self._sinks:
            if stamp_ns is None:
                stamp = self._steps * self.config.dt if t is None else _time(t)
                stamp_ns = round(stamp * 1e9)
            measured = len(self._rows["t"]) > rows
            pose = as_pose(T_wc) if measured else None
            for sink in self._sinks:
                sink.on_step(self, v_c, int(stamp_ns), measured, frame, pose)
        self._steps += 1
        return v_c

    def _iterate(
        self,
        frame: npt.ArrayLike,
        plane: npt.ArrayLike | None = None,
        T_wc: pin.SE3 | npt.ArrayLike | None = None,
        t: float | None = None,
    ) -> np.ndarray:
        """One servo iteration (:class:`legvs.loop.step.ServoStep`): the twist for this frame.

        Args:
            frame: ``(H, W, 3)`` RGB or ``(H, W)`` grey image of the calibrated size.
            plane: Target plane ``(A, B, C)`` in the camera frame [1/m] (default
                :attr:`default_plane`).
            T_wc: Camera pose (``pin.SE3`` or ``(4, 4)``), recorded only.
            t: Time stamp [s] (default: the frame index times the scenario's period).

        Returns:
            ``(6,)`` camera twist ``(v, w)`` in the camera frame [m/s, rad/s]; zeros when
            the target is lost or the error diverged (see :attr:`status`). After
            convergence the twist keeps servoing (it tends to zero).

        Raises:
            InputError: a frame that is not an image or of another size, a bad plane, pose
                or time stamp (nothing is recorded for it).
        """
        check_numbers(frame=frame, plane=plane, T_wc=T_wc, t=t)  # no 10**400: no float holds it
        pose = as_pose(T_wc)
        stamp = None if t is None else _time(t)
        p = _plane(plane, self.default_plane)
        try:
            m = self.measure(frame)
            it = self._step(Observation(m.xy, p, m.moments))
        except STOPPING_ERRORS as exc:
            self.status, self.message = stop_status(exc)
            return np.zeros(6)
        self.error, self.last, self.measurement = it.error, it.value, m
        k = len(self._rows["t"])
        row = {"t": k * self.config.dt if stamp is None else stamp, "s": it.value.s}
        row |= {"e": it.error, "v": it.v_c, "T": pose, "xy": m.xy, "L": it.value.L}
        for key, value in row.items():
            self._rows[key].append(np.asarray(value, dtype=float))
        if it.verdict == "diverged":
            self.status, self.message = "diverged", it.message
            return np.zeros(6)
        self._jitter = it.jitter
        if it.verdict == "converged":
            self.status, self.message = "converged", f"converged after {k + 1} frames"
        elif it.verdict == "stagnated":
            L_hat = interaction_estimate(it.value.L, self.goal.L_star, self.law.interaction)
            reach = law_reach(L_hat, it.error)
            self.status, self.message = classify(
                "stagnated", it.message, it.norm, self.match_tol, None, None, (0.0, 0.0),
                reach=reach,
            )  # fmt: skip
        else:
            self.status, self.message = "running", f"|s - s*| = {it.norm:.3g}"
        return it.v_c

    @property
    def match_tol(self) -> float:
        """``|s - s*|`` within which the features are at ``s*`` as well as the frames tell:
        :func:`legvs.loop.status.match_tolerance` of the error's jitter so far."""
        c = self.config
        return match_tolerance(c.feature_tol, c.floor_factor, None, self._jitter)

    # -- record --------------------------------------------------------------------------
    def trajectory(self) -> Trajectory:
        """The record so far (one row per frame where the target was measured)."""
        r = self._rows
        n, k = len(r["t"]), len(self.goal.s_star)
        names = self.goal.features.names()

        def arr(key: str, shape: tuple[int, ...]) -> np.ndarray:
            return np.array(r[key]) if n else np.zeros((0, *shape))

        T = arr("T", (4, 4))
        L = arr("L", (k, 6))
        L_hat = estimates(L, self.goal.L_star, self.law.interaction)
        et, er = np.full(n, np.nan), np.full(n, np.nan)  # the desired pose is unknown
        # the caller stopped giving frames while the servo was still running
        status = {"running": "stopped", "ready": "stopped"}.get(self.status, self.status)
        n_pts = len(r["xy"][0]) if n else 0
        return Trajectory(
            names=names,
            s_star=self.goal.s_star,
            L_star=self.goal.L_star,
            t=arr("t", ()),
            s=arr("s", (k,)),
            error=arr("e", (k,)),
            v_c=arr("v", (6,)),
            T_wc=T,
            xy=arr("xy", (n_pts, 2)),
            condition=condition_numbers(L_hat),
            translation_error=et,
            rotation_error=er,
            status=status,
            message=self.message,
            wall_time_s=time.perf_counter() - self._wall0,
            xy_star=self.goal.xy_star,
            L=L,
            feature_tol=self.config.feature_tol,
            settle_iterations=self.config.settle_iterations or 1,
            match_tol=self.match_tol,
            feature_jitter=self._jitter,
            stall_iterations=self._step.stall_window,
            goal_tolerance=self.config.goal_tolerance,
            near_goal_tolerance=self.config.near_goal_tolerance,
        )

    def save(self, directory: str | Path) -> dict[str, object]:
        """Write the record like ``legvs run``: ``summary.json``, ``trajectory.npz``,
        ``trajectory.csv``, ``scenario.yaml`` and the plots. Returns the summary."""
        from legvs.features.registry import format_feature_spec
        from legvs.runs.record import write_record

        sc = self.scenario
        return write_record(
            Path(directory),
            self.trajectory(),
            sc,
            format_feature_spec(sc.features.set, sc.features.options),
            sc.backend,
            None,
            sc.output.plots,
        )


def goal_at_pose(
    features: FeatureSet,
    target: Target,
    T_oc_star: pin.SE3,
    calibration: Calibration,
    source: str = "<scenario>",
) -> Goal:
    """The goal seen from ``T_oc_star``: ``s*`` and ``L*`` from the target's exact geometry.

    The desired pose is checked against the calibrated camera's view only to warn: a goal
    outside the real camera's view can still be measured against (the frames decide).

    Raises:
        InputError: features undefined at the desired pose.
    """
    from legvs.core.geometry import project, transform_points
    from legvs.errors import DegenerateError

    try:
        return desired_state(features, target, calibration.intrinsics(), 0.5, T_oc_star)
    except TargetLost as exc:
        warnings.warn(
            f"{source}: desired: the target at the desired pose is not wholly in view of the "
            f"calibrated camera ({calibration.width}x{calibration.height}: {exc}); s* and L* "
            "come from its exact geometry there",
            stacklevel=3,
        )
    xy = project(transform_points(T_oc_star.inverse(), target.points_3d))
    plane = plane_parameters(T_oc_star.inverse())
    moments = target.moments(xy, features.moment_order())
    try:
        return bind_goal(features, Observation(xy, plane, moments), T_oc_star)
    except DegenerateError as exc:
        raise InputError(f"{source}: desired: expected features defined there, got {exc}") from None


def _time(t: object) -> float:
    try:
        value = float(t)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"t: expected a time stamp [s], got {type(t).__name__}") from None
    if not np.isfinite(value):
        raise InputError(f"t: expected a finite time stamp [s], got {value}")
    return value
