"""A servo object for a real eye-in-hand loop: one frame in, one camera twist out.

A user's robot loop calls :meth:`Servo.step` once per camera frame::

    from legvs import Servo

    servo = Servo.from_scenario("my.yaml", calibration="cam.yaml")
    servo.teach(goal_frame)             # or keep the goal of the scenario's desired pose
    while servo.status in ("ready", "running"):
        v_c = servo.step(camera.read())  # (6,) twist of the camera, camera frame
        robot.send_camera_twist(v_c)     # docs/real-robot.md
    servo.save("runs/real-1")            # summary.json, trajectory.npz/.csv, plots

Each step measures the target in the frame (:class:`legvs.measure.TargetMeasurer`:
segmentation, sub-pixel centroids, undistortion), evaluates the scenario's bound feature
set at the plane ``1/Z = A x + B y + C`` (default: parallel at the desired depth,
``(0, 0, 1/Z*)``; pass ``plane=`` when a depth estimate is available), and applies the
scenario's servo law ``v_c = -lambda L^+ (s - s*)`` (:func:`legvs.control.servo`: gain,
``L^``, pseudo-inverse, the velocity limits ``control.max_linear`` / ``max_angular``).

Frames: the twist ``v_c = (vx, vy, vz, wx, wy, wz)`` is the camera's velocity expressed in
the camera's vision frame (x right, y down, z forward along the optical axis) [m/s, rad/s].

The record of the run so far is a :class:`legvs.trajectory.Trajectory` (the same record as
``legvs run``), written by :meth:`Servo.save` with :func:`legvs.experiment.write_outputs`.
Camera poses are unknown to the servo: they are recorded when the caller passes ``T_wc``
(e.g. from the robot's forward kinematics), else NaN, and so are the pose errors.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.calibration import Calibration, camera_intrinsics, load_calibration
from legvs.control import ServoLaw, interaction_estimate, servo
from legvs.errors import DegenerateError, InputError, TargetLost
from legvs.features.base import FeatureSet, FeatureValue
from legvs.linalg import condition_numbers
from legvs.measure import Measurement, TargetMeasurer
from legvs.runner import RunConfig, bind_goal, desired_state
from legvs.scenario import Scenario
from legvs.sim.observation import Observation
from legvs.targets import Target
from legvs.trajectory import Trajectory
from legvs.visibility import FeatureIndex
from legvs.vision import VisionConfig

#: Values of :attr:`Servo.status`.
SERVO_STATUSES: tuple[str, ...] = ("ready", "running", "converged", "target_lost", "diverged")


@dataclass(frozen=True)
class Goal:
    """The desired features: the bound feature set, ``s*``, ``L*`` and the goal's points.

    Attributes:
        features: The feature set bound at the goal (``a*``, ``Z*``, automatic options).
        s_star: ``(k,)`` desired features; L_star: ``(k, 6)`` their interaction matrix.
        xy_star: ``(N, 2)`` normalized image points (or region centroid) at the goal.
        plane_star: ``(3,)`` plane ``(A, B, C)`` at the goal [1/m].
        taught: ``"scenario"`` (projected at the desired pose) or ``"image"``.
    """

    features: FeatureSet
    s_star: np.ndarray
    L_star: np.ndarray
    xy_star: np.ndarray
    plane_star: np.ndarray
    taught: str


def _plane(plane: npt.ArrayLike | None, default: np.ndarray, what: str = "plane") -> np.ndarray:
    if plane is None:
        return default
    p = np.asarray(plane, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)) or p[2] <= 0:
        raise InputError(f"{what}: expected (A, B, C) with C = 1/Z > 0 [1/m], got {p.tolist()}")
    return p


class Servo:
    """The image-moment servo of one scenario, for frames of a calibrated camera.

    Build it with :meth:`from_scenario`. Attributes after each :meth:`step`:
    :attr:`status` (one of :data:`SERVO_STATUSES`), :attr:`error` (``s - s*``, or None before
    the first measured frame), :attr:`message` (why the status), :attr:`last` (the latest
    :class:`FeatureValue`) and :attr:`measurement`.

    Args:
        scenario: The validated scenario (target, features, control).
        calibration: The real camera.
        measurer: How the target is measured in a frame.
        goal: The desired features.
        law: The servo law; config: the loop settings (``dt``, tolerances, divergence).
        target: The target geometry (for the goal from the desired pose).
        T_oc_star: Desired camera pose in the target frame.
    """

    def __init__(
        self,
        scenario: Scenario,
        calibration: Calibration,
        measurer: TargetMeasurer,
        goal: Goal,
        law: ServoLaw,
        config: RunConfig,
        target: Target,
        T_oc_star: pin.SE3,
    ) -> None:
        self.scenario = scenario
        self.calibration = calibration
        self.measurer = measurer
        self.goal = goal
        self.law = law
        self.config = config
        self.target = target
        self.T_oc_star = T_oc_star
        self.reset()

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_scenario(
        cls,
        path: str | Path,
        calibration: str | Path | Calibration | None = None,
        overrides: list[str] | tuple[str, ...] = (),
        centroid: str = "weighted",
        vision: VisionConfig | None = None,
    ) -> Servo:
        """The servo of a scenario file for a calibrated camera.

        The goal is the scenario's desired pose (the target projected there exactly) until
        :meth:`teach` replaces it by a goal image.

        Args:
            path: Scenario YAML file (its target, desired pose, features and control).
            calibration: Calibration file or object; default the scenario's
                ``camera.calibration``, else the pinhole of ``camera.resolution`` and
                ``camera.fovy_deg``.
            overrides: ``key.path=value`` scenario overrides.
            centroid: ``weighted`` (grey-level) or ``binary`` dot centroids
                (:mod:`legvs.measure`).
            vision: Threshold and smallest component (default :class:`VisionConfig`).

        Raises:
            InputError: a bad scenario or calibration file (named, with the key).
        """
        from legvs import experiment, scenario

        sc = scenario.load(path, list(overrides))
        if isinstance(calibration, Calibration):
            cal = calibration
        elif calibration is not None:
            cal = load_calibration(calibration)
        else:
            cal = Calibration.from_intrinsics(camera_intrinsics(sc.camera))
        # The desired pose needs no robot: prepare it as a free-flying camera.
        prep = experiment.prepare(dataclasses.replace(sc, backend="kinematic"), str(path))
        features = prep.features
        measurer = TargetMeasurer(
            cal,
            sc.target.kind,
            len(prep.target.points),
            features.moment_order(),
            vision or VisionConfig(),
            centroid,
        )
        try:
            ds = desired_state(
                features, prep.target, cal.intrinsics(), sc.desired.depth, prep.T_oc_star
            )
        except TargetLost as exc:
            raise InputError(
                f"{path}: desired: expected the whole target in view of the calibrated camera "
                f"({cal.width}x{cal.height}), got: {exc}"
            ) from None
        plane_star = _pose_plane(prep.T_oc_star)
        goal = Goal(ds.features, ds.s_star, ds.L_star, ds.xy_star, plane_star, "scenario")
        return cls(sc, cal, measurer, goal, prep.law, prep.config, prep.target, prep.T_oc_star)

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
        m = self.measurer.measure(frame, "goal image")
        unbound = dataclasses.replace(self.goal.features, z_star=None, a_star=None)
        ds = bind_goal(unbound, Observation(m.xy, plane_star, m.moments), pin.SE3.Identity())
        self.goal = Goal(ds.features, ds.s_star, ds.L_star, m.xy, plane_star, "image")
        self.reset()
        return self.goal

    def reset(self) -> None:
        """Forget the record and the status (keep the goal)."""
        self.status = "ready"
        self.message = "no frame yet"
        self.error: np.ndarray | None = None
        self.last: FeatureValue | None = None
        self.measurement: Measurement | None = None
        self._rows: dict[str, list[np.ndarray]] = {
            k: [] for k in ("t", "s", "e", "v", "T", "xy", "L")
        }
        self._e0: float | None = None
        self._wall0 = time.perf_counter()

    # -- measuring -----------------------------------------------------------------------
    def evaluate(
        self, frame: npt.ArrayLike, plane: npt.ArrayLike | None = None
    ) -> tuple[Measurement, FeatureValue]:
        """Measure the target in ``frame`` and evaluate the features and ``L`` at ``plane``.

        Raises:
            TargetLost: when the target is not found; DegenerateError: features undefined.
        """
        m = self.measurer.measure(frame)
        fv = self.goal.features.evaluate(m.moments, _plane(plane, self.default_plane))
        return m, fv

    def step(
        self,
        frame: npt.ArrayLike,
        plane: npt.ArrayLike | None = None,
        T_wc: pin.SE3 | npt.ArrayLike | None = None,
        t: float | None = None,
    ) -> np.ndarray:
        """One servo iteration: the camera twist for this frame.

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
        """
        try:
            m, fv = self.evaluate(frame, plane)
        except TargetLost as exc:
            self.status, self.message = "target_lost", str(exc)
            return np.zeros(6)
        except DegenerateError as exc:
            self.status, self.message = "diverged", str(exc)
            return np.zeros(6)
        e = fv.error(self.goal.s_star)
        norm_e = math.sqrt(float(e @ e))
        self._e0 = norm_e if self._e0 is None else self._e0
        self.error, self.last, self.measurement = e, fv, m
        if not math.isfinite(norm_e) or norm_e > self.config.divergence * max(self._e0, 1e-12):
            self.status, self.message = "diverged", f"feature error grew to {norm_e:.3g}"
            return np.zeros(6)
        e_law = e  # what the law sees (the visibility guard may shape it)
        if self.law.visibility is not None:
            index = FeatureIndex.of(self.goal.features.names(), self.goal.features.angles())
            e_law = self.law.visibility.error(
                fv.s, self.goal.s_star, e, m.xy, index, self.calibration.intrinsics()
            )
        v = servo(e_law, fv.L, self.goal.L_star, self.law).v_c
        k = len(self._rows["t"])
        pose = np.full((4, 4), np.nan)
        if T_wc is not None:
            pose = T_wc.homogeneous if isinstance(T_wc, pin.SE3) else np.asarray(T_wc, float)
        row = {"t": k * self.config.dt if t is None else float(t), "s": fv.s, "e": e, "v": v}
        row |= {"T": pose, "xy": m.xy, "L": fv.L}
        for key, value in row.items():
            self._rows[key].append(np.asarray(value, dtype=float))
        if norm_e < self.config.feature_tol:
            self.status, self.message = "converged", f"converged after {k + 1} frames"
        else:
            self.status, self.message = "running", f"|s - s*| = {norm_e:.3g}"
        return v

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
        L_hat = np.broadcast_to(
            interaction_estimate(L, self.goal.L_star, self.law.interaction), L.shape
        )
        et, er = np.full(n, np.nan), np.full(n, np.nan)  # the desired pose is unknown
        status = {"running": "interrupted", "ready": "interrupted"}.get(self.status, self.status)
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
        )

    def save(self, directory: str | Path) -> dict[str, object]:
        """Write the record like ``legvs run``: ``summary.json``, ``trajectory.npz``,
        ``trajectory.csv``, ``scenario.yaml`` and the plots. Returns the summary."""
        from legvs.experiment import write_record

        sc = self.scenario
        return write_record(
            Path(directory),
            self.trajectory(),
            sc,
            sc.features.set,
            sc.backend,
            None,
            sc.output.plots,
        )


def _pose_plane(T_oc: pin.SE3) -> np.ndarray:
    from legvs.geometry import plane_parameters

    return plane_parameters(T_oc.inverse())
