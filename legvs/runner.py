"""The closed servo loop and its record (:class:`Trajectory`).

The loop is backend-agnostic: a backend observes (``Observation``: image points, plane,
moments) and applies a camera twist for one period. Each iteration evaluates the bound
feature set, the servo law and the backend step, and records everything.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera import Intrinsics
from legvs.control import ServoLaw, interaction_estimate, servo
from legvs.errors import DegenerateError, TargetLost, expect
from legvs.features.base import FeatureSet
from legvs.linalg import condition_numbers
from legvs.sim.kinematic import FreeFlyingCamera
from legvs.sim.mujoco import EyeInHand
from legvs.sim.observation import Observation
from legvs.status import backend_goals, classify, goal_error, goal_errors, goal_tolerance
from legvs.targets import Target, desired_pose

#: 640x480, 75 deg vertical field of view: the paper's quadrilateral spans y in [-0.6, 0.5]
#: (normalized) at the desired pose, outside a 60 deg field of view.
DEFAULT_INTRINSICS = Intrinsics.from_fovy(640, 480, 75.0)

STATUSES: tuple[str, ...] = (
    "converged",
    "false_equilibrium",
    "max_iterations",
    "target_lost",
    "diverged",
    "unreachable",
    "interrupted",
    "failed",
)


class Backend(Protocol):
    """What the loop needs from a simulator."""

    T_wc: pin.SE3

    def observe(self) -> Observation: ...

    def step(self, v_c: npt.ArrayLike, dt: float) -> None: ...

    def record(self) -> dict[str, np.ndarray]:
        """Backend-specific values recorded each iteration (e.g. joint positions)."""
        ...


@dataclass(frozen=True)
class RunConfig:
    """Loop settings.

    Attributes:
        dt: Control period [s].
        max_iterations: Iteration budget.
        feature_tol: Converged when ``|s - s*| <`` this.
        translation_tol: Also converged when the pose is within this [m] ...
        rotation_tol: ... and this [deg] (both must be set to be used).
        divergence: Diverged when ``|e|`` exceeds this multiple of the initial ``|e|``.
        goal_translation_tol, goal_rotation_tol: Goal tolerances [m], [deg] of
            :func:`legvs.status.classify` (None: the backend's default).
    """

    dt: float = 0.04
    max_iterations: int = 2000
    feature_tol: float = 1e-7
    translation_tol: float | None = None
    rotation_tol: float | None = None
    divergence: float = 100.0
    goal_translation_tol: float | None = None
    goal_rotation_tol: float | None = None

    def __post_init__(self) -> None:
        expect(self.dt > 0, "run.dt", "a positive period in seconds", self.dt)
        expect(
            self.max_iterations >= 1, "run.max_iterations", "an integer >= 1", self.max_iterations
        )
        expect(self.feature_tol > 0, "run.feature_tol", "a positive tolerance", self.feature_tol)


@dataclass(frozen=True)
class Trajectory:
    """Everything a run recorded (one row per iteration).

    Attributes:
        names: Feature names.
        s_star: ``(k,)`` desired features; ``L_star``: ``(k, 6)`` their interaction matrix.
        t: ``(n,)`` time [s]; ``s``, ``error``: ``(n, k)``; ``v_c``: ``(n, 6)`` [m/s, rad/s];
        T_wc: ``(n, 4, 4)`` camera poses; ``xy``: ``(n, N, 2)`` image points;
        condition: ``(n,)`` condition number of ``L^``; translation_error [m] and
        rotation_error [deg]: ``(n,)`` pose errors to the desired pose.
        status: One of :data:`STATUSES`; message: why the run stopped.
        extra: Backend-specific ``(n, ...)`` series (joint positions for the arm).
        xy_star: ``(N, 2)`` image points seen at the desired pose.
        L: ``(n, k, 6)`` interaction matrices at the current pose.
    """

    names: tuple[str, ...]
    s_star: np.ndarray
    L_star: np.ndarray
    t: np.ndarray
    s: np.ndarray
    error: np.ndarray
    v_c: np.ndarray
    T_wc: np.ndarray
    xy: np.ndarray
    condition: np.ndarray
    translation_error: np.ndarray
    rotation_error: np.ndarray
    status: str
    message: str = ""
    wall_time_s: float = 0.0
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    xy_star: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    L: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 6)))

    @property
    def iterations(self) -> int:
        return len(self.t)

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def summary(self) -> dict[str, object]:
        """Scalar results (JSON-ready)."""

        def last(a: np.ndarray) -> float | None:
            return float(a[-1]) if len(a) else None

        cond = self.condition[np.isfinite(self.condition)]
        return {
            "status": self.status,
            "converged": self.converged,
            "message": self.message,
            "iterations": self.iterations,
            "sim_time_s": float(self.t[-1]) if len(self.t) else 0.0,
            "wall_time_s": self.wall_time_s,
            "final_feature_error": float(np.linalg.norm(self.error[-1])) if len(self.t) else None,
            "final_translation_error_m": last(self.translation_error),
            "final_rotation_error_deg": last(self.rotation_error),
            "min_condition_number": float(cond.min()) if len(cond) else None,
            "max_condition_number": float(cond.max()) if len(cond) else None,
        }

    def save_npz(self, path: str) -> None:
        """Write every array (and the status) to an ``.npz`` file."""
        np.savez_compressed(
            path,
            names=np.array(self.names),
            s_star=self.s_star,
            L_star=self.L_star,
            t=self.t,
            s=self.s,
            error=self.error,
            v_c=self.v_c,
            T_wc=self.T_wc,
            xy=self.xy,
            condition=self.condition,
            translation_error=self.translation_error,
            rotation_error=self.rotation_error,
            status=np.array(self.status),
            xy_star=self.xy_star,
            L=self.L,
            **self.extra,
        )


def run_loop(
    backend: Backend,
    features: FeatureSet,
    s_star: np.ndarray,
    L_star: np.ndarray,
    law: ServoLaw,
    config: RunConfig,
    T_wc_star: pin.SE3,
    on_iteration: Callable[[int, Observation], None] | None = None,
) -> Trajectory:
    """Run the servo loop until convergence, loss, divergence or the iteration budget.

    Never raises from inside the loop: Ctrl-C gives the status ``interrupted`` and an
    exception the status ``failed`` (with its message), and the record is returned.
    The pose errors and the condition numbers of ``L^`` are computed from the record once
    the loop ends (batched), so the loop itself does only what the servo needs.

    Args:
        backend: The simulator (observes, steps).
        features: A *bound* feature set.
        s_star, L_star: Desired features and their interaction matrix.
        law: Servo law.
        config: Loop settings.
        T_wc_star: Desired camera pose (for the recorded pose errors).
        on_iteration: Called with the iteration index and observation after each record
            (progress bars, video frames).
    """
    rec: dict[str, list] = {k: [] for k in ("s", "e", "v", "T", "xy", "L")}
    status, message = "max_iterations", f"{config.max_iterations} iterations without converging"
    pose_tol = config.translation_tol is not None and config.rotation_tol is not None
    e0 = None
    goals = backend_goals(backend, T_wc_star)  # the goal and its symmetric equivalents
    extras: dict[str, list[np.ndarray]] = {}
    start = time.perf_counter()
    try:
        for k in range(config.max_iterations):
            try:
                obs = backend.observe()
                fv = features.evaluate(obs.moments, obs.plane)
            except TargetLost as exc:
                status, message = "target_lost", str(exc)
                break
            except DegenerateError as exc:
                status, message = "diverged", str(exc)
                break
            e = fv.error(s_star)
            ctrl = servo(e, fv.L, L_star, law)
            norm_e = math.sqrt(float(e @ e))
            e0 = norm_e if e0 is None else e0
            rec["s"].append(fv.s)
            rec["e"].append(e)
            rec["v"].append(ctrl.v_c)
            rec["T"].append(backend.T_wc.homogeneous)
            rec["xy"].append(obs.xy)
            rec["L"].append(fv.L)
            for key, value in backend.record().items():
                extras.setdefault(key, []).append(value)
            if on_iteration is not None:
                on_iteration(k, obs)
            converged = norm_e < config.feature_tol
            if pose_tol and not converged:
                et, er = goal_error(backend.T_wc, goals)
                converged = et < config.translation_tol and er < config.rotation_tol  # type: ignore[operator]
            if converged:
                status, message = "converged", f"converged after {k + 1} iterations"
                break
            if not math.isfinite(norm_e) or norm_e > config.divergence * max(e0, 1e-12):
                status, message = "diverged", f"feature error grew to {norm_e:.3g}"
                break
            backend.step(ctrl.v_c, config.dt)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user"
    except Exception as exc:  # keep what was recorded; the caller reports the failure
        status, message = "failed", f"{type(exc).__name__}: {exc}"
    k = len(features.names())
    n = min(len(values) for values in rec.values())  # an exception may cut a row short

    def arr(key: str, shape: tuple[int, ...]) -> np.ndarray:
        return np.array(rec[key][:n]) if n else np.zeros((0, *shape))

    n_pts = len(rec["xy"][0]) if n else 0
    T = arr("T", (4, 4))
    L = arr("L", (k, 6))
    et, er = goal_errors(T, goals)
    status, message = classify(
        status,
        message,
        float(np.linalg.norm(rec["e"][n - 1])) if n else None,
        config.feature_tol,
        float(et[-1]) if n else None,
        float(er[-1]) if n else None,
        goal_tolerance(
            "kinematic" if isinstance(backend, FreeFlyingCamera) else "mujoco",
            config.goal_translation_tol,
            config.goal_rotation_tol,
        ),
    )
    # L^ of every iteration; "desired" is the one L*, repeated
    L_hat = np.broadcast_to(interaction_estimate(L, np.asarray(L_star), law.interaction), L.shape)
    condition = condition_numbers(L_hat)
    return Trajectory(
        names=features.names(),
        s_star=np.asarray(s_star),
        L_star=np.asarray(L_star),
        t=np.arange(n) * config.dt,
        s=arr("s", (k,)),
        error=arr("e", (k,)),
        v_c=arr("v", (6,)),
        T_wc=T,
        xy=arr("xy", (n_pts, 2)),
        condition=condition,
        translation_error=et,
        rotation_error=er,
        status=status,
        message=message,
        wall_time_s=time.perf_counter() - start,
        extra={key: np.array(values[:n]) for key, values in extras.items()},
        L=L,
    )


@dataclass(frozen=True)
class DesiredState:
    """The goal of a run: the bound features, ``s*``, ``L*`` and the desired pose."""

    features: FeatureSet
    s_star: np.ndarray
    L_star: np.ndarray
    T_wc_star: pin.SE3
    xy_star: np.ndarray


def bind_goal(features: FeatureSet, observation: Observation, T_wc_star: pin.SE3) -> DesiredState:
    """Bind ``features`` to what the camera sees at the desired pose (teach by showing).

    ``Z*`` is ``1 / C*`` of the observed plane (the desired pose is parallel to the target).
    """
    z_star = 1.0 / float(observation.plane[2])
    bound = features.bind(observation.moments, z_star)
    fv = bound.evaluate(observation.moments, observation.plane)
    return DesiredState(bound, fv.s, fv.L, T_wc_star, observation.xy)


def desired_state(
    features: FeatureSet,
    target: Target,
    intrinsics: Intrinsics,
    depth: float = 0.5,
    T_wc_star: pin.SE3 | None = None,
) -> DesiredState:
    """Bind ``features`` at the desired pose (default: parallel at ``depth``, centred)."""
    T_star = desired_pose(target, depth) if T_wc_star is None else T_wc_star
    cam = FreeFlyingCamera(target, T_star, intrinsics, features.moment_order())
    return bind_goal(features, cam.observe(noisy=False), T_star)


def simulate_kinematic(
    features: FeatureSet,
    target: Target,
    T_wc0: pin.SE3,
    law: ServoLaw | None = None,
    config: RunConfig | None = None,
    intrinsics: Intrinsics | None = None,
    depth: float = 0.5,
    noise_px: float = 0.0,
    seed: int = 0,
    T_wc_star: pin.SE3 | None = None,
    on_iteration: Callable[[int, Observation], None] | None = None,
) -> Trajectory:
    """Servo a free-flying camera from ``T_wc0`` to the desired pose of ``target``.

    Args:
        features: An unbound feature set (bound here at the desired pose).
        target: The planar target.
        T_wc0: Initial camera pose in the world (target) frame.
        law: Servo law (default :class:`ServoLaw`: gain 0.5, ``L^`` the mean of ``L`` and ``L*``).
        config: Loop settings.
        intrinsics: Camera (default :data:`DEFAULT_INTRINSICS`).
        depth: Desired depth ``Z*`` [m].
        noise_px: Image noise [pixel]; seed: its seed.
        T_wc_star: Desired pose (default: parallel at ``depth``, centred).
        on_iteration: See :func:`run_loop`.
    """
    intr = intrinsics or DEFAULT_INTRINSICS
    goal = desired_state(features, target, intr, depth, T_wc_star)
    cam = FreeFlyingCamera(target, T_wc0, intr, goal.features.moment_order(), noise_px, seed)
    tr = run_loop(
        cam,
        goal.features,
        goal.s_star,
        goal.L_star,
        law or ServoLaw(),
        config or RunConfig(),
        goal.T_wc_star,
        on_iteration,
    )
    return dataclasses.replace(tr, xy_star=goal.xy_star)


def simulate_arm(
    features: FeatureSet,
    sim: EyeInHand,
    T_oc_star: pin.SE3,
    start: pin.SE3 | npt.ArrayLike,
    law: ServoLaw | None = None,
    config: RunConfig | None = None,
    on_iteration: Callable[[int, Observation], None] | None = None,
) -> Trajectory:
    """Servo the eye-in-hand camera of ``sim`` to ``T_oc_star``.

    The goal is taught by showing: the arm is placed (IK) at the desired camera pose, the
    target is rendered and segmented without noise, and ``s*``, ``L*`` come from that
    image. The arm then starts from ``start`` (a camera pose in the target frame, solved by
    IK, or a joint configuration) at rest.

    Args:
        features: An unbound feature set.
        sim: The eye-in-hand backend (:func:`legvs.sim.mujoco.make_eye_in_hand`).
        T_oc_star: Desired camera pose in the target frame.
        start: Start camera pose in the target frame, or ``(nq,)`` joint angles [rad].
        law: Servo law (default :class:`ServoLaw`).
        config: Loop settings (default: ``dt = 1/30 s``).
        on_iteration: See :func:`run_loop`.

    Raises:
        UnreachableError: if the desired or start pose has no IK solution in the limits.
    """
    T_wo = sim.target.T_wo
    q_star = sim.arm.inverse_kinematics(T_wo * T_oc_star)
    sim.reset(q_star)
    goal = bind_goal(features, sim.observe(noisy=False), sim.T_wc)
    sim.goal_xy = goal.xy_star
    if isinstance(start, pin.SE3):
        q0 = sim.arm.inverse_kinematics(T_wo * start, seeds=[q_star, sim.arm.q_home])
    else:
        q0 = np.asarray(start, dtype=float)
        expect(
            q0.shape == (sim.arm.model.nq,) and sim.arm.within_limits(q0),
            "start.joints",
            f"{sim.arm.model.nq} joint angles inside the limits",
            q0.tolist(),
        )
    sim.reset(q0)
    tr = run_loop(
        sim,
        goal.features,
        goal.s_star,
        goal.L_star,
        law or ServoLaw(),
        config or RunConfig(dt=1.0 / 30.0),
        goal.T_wc_star,
        on_iteration,
    )
    return dataclasses.replace(tr, xy_star=goal.xy_star)
