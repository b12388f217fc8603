"""The closed servo loop: a :class:`Goal`, a backend, a servo law -> a :class:`Trajectory`.

The loop is backend-agnostic (:class:`legvs.sim.base.Backend`): a backend observes
(``Observation``: image points, plane, moments) and applies a camera twist for one
period. Each iteration is the one servo step of :class:`legvs.loop.step.ServoStep`
(features, law, stopping rules), then the backend's step; everything is recorded. The goal
is taught by showing (:func:`teach`); :func:`servo_run` is a whole run as every entry point
runs it (the feature floor measured at the goal, then the loop). The run stops at a fixed
point (:mod:`legvs.loop.step`: the feature tolerance, a pose test, or the error no longer
changing) and is named by :func:`legvs.loop.status.classify`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.control import rules
from legvs.control.law import ServoLaw, interaction_estimate
from legvs.core.linalg import condition_numbers
from legvs.errors import DegenerateError, TargetLost, expect
from legvs.features.base import FeatureSet
from legvs.loop.status import (
    GOAL_TOLERANCE,
    NEAR_GOAL_TOLERANCE,
    classify,
    goal_error,
    goal_errors,
    goal_tolerance,
    match_tolerance,
)
from legvs.loop.step import STOPPING_ERRORS, Goal, ServoStep, bind_goal, stop_status
from legvs.loop.trajectory import Trajectory
from legvs.sim.base import Backend
from legvs.sim.kinematic import FreeFlyingCamera
from legvs.sim.observation import Observation
from legvs.targets import Target, desired_pose

if TYPE_CHECKING:
    from legvs.sim.mujoco import EyeInHand

#: 640x480, 75 deg vertical field of view: the paper's quadrilateral spans y in [-0.6, 0.5]
#: (normalized) at the desired pose, outside a 60 deg field of view.
DEFAULT_INTRINSICS = Intrinsics.from_fovy(640, 480, 75.0)
#: Most features whose interaction matrices a record keeps at every iteration (a
#: photometric set has thousands: its record keeps the conditioning of ``L^`` only).
RECORD_L_MAX = 64


@dataclass(frozen=True)
class RunConfig:
    """Loop settings. The defaults are the scenario's (``control.*``, ``camera.rate_hz``:
    :mod:`legvs.scenario.spec` reads them from here), so the Python API and ``legvs run``
    give the same run.

    Attributes:
        dt: Control period [s].
        max_iterations: Iteration budget.
        feature_tol: Converged when ``|s - s*| <`` this.
        translation_tol: Also converged when the pose is within this [m] ...
        rotation_tol: ... and this [deg] (both must be set to be used; each at most the
            goal tolerance: :attr:`pose_stop`).
        divergence: Diverged when ``|e|`` exceeds this multiple of the initial ``|e|``.
        goal_translation_tol, goal_rotation_tol: Goal tolerances [m], [deg] of
            :func:`legvs.loop.status.classify` (None: :data:`legvs.loop.status.GOAL_TOLERANCE`).
        floor_factor: The features are at ``s*`` when ``|s - s*|`` is below
            ``max(feature_tol, floor_factor x max(floor, jitter))``
            (:func:`legvs.loop.status.match_tolerance`: ``floor`` measured at the goal by
            :func:`feature_floor`, ``jitter`` the error's own at the stop); 0: never measured.
            It names a stop, it never stops a run.
        settle_iterations: Converged once ``|s - s*| < feature_tol`` has held for this many
            consecutive iterations (None or 1: at the first crossing).
        stall_window: The stagnation window in time constants ``1 / lambda`` of the
            smallest gain (:func:`legvs.control.rules.stall_iterations`; None: no
            stagnation rule).
        stall_change: Relative change of ``|s - s*|`` between the window's halves below
            which the error has stagnated (:func:`legvs.control.rules.stagnation`).
        near_goal_translation_tol, near_goal_rotation_tol: A fixed point at ``s*`` within
            these [m], [deg] but beyond the goal tolerance is ``near_goal``, beyond them a
            false equilibrium.
    """

    dt: float = 1.0 / 30.0
    max_iterations: int = 1500
    feature_tol: float = 1e-6
    translation_tol: float | None = None
    rotation_tol: float | None = None
    divergence: float = 100.0
    goal_translation_tol: float | None = GOAL_TOLERANCE[0]
    goal_rotation_tol: float | None = GOAL_TOLERANCE[1]
    floor_factor: float = 3.0
    settle_iterations: int | None = None
    stall_window: float | None = 3.0
    stall_change: float = 0.01
    near_goal_translation_tol: float = NEAR_GOAL_TOLERANCE[0]
    near_goal_rotation_tol: float = NEAR_GOAL_TOLERANCE[1]

    def __post_init__(self) -> None:
        expect(self.dt > 0, "run.dt", "a positive period in seconds", self.dt)
        expect(
            self.max_iterations >= 1, "run.max_iterations", "an integer >= 1", self.max_iterations
        )
        expect(self.feature_tol > 0, "run.feature_tol", "a positive tolerance", self.feature_tol)
        expect(
            self.settle_iterations is None or self.settle_iterations >= 1,
            "run.settle_iterations",
            "an integer >= 1 or None",
            self.settle_iterations,
        )
        expect(
            self.stall_window is None or self.stall_window > 0,
            "run.stall_window",
            "a positive number of time constants or None",
            self.stall_window,
        )
        expect(self.stall_change > 0, "run.stall_change", "a positive change", self.stall_change)

    @property
    def goal_tolerance(self) -> tuple[float, float]:
        """``(translation [m], rotation [deg])`` of :func:`legvs.loop.status.classify`."""
        return goal_tolerance(self.goal_translation_tol, self.goal_rotation_tol)

    @property
    def pose_stop(self) -> tuple[float, float] | None:
        """``(translation [m], rotation [deg])`` of the pose stopping rule, each at most the
        goal tolerance (a pose test never stops a run outside the goal), or None."""
        if self.translation_tol is None or self.rotation_tol is None:
            return None
        goal_t, goal_r = self.goal_tolerance
        return min(self.translation_tol, goal_t), min(self.rotation_tol, goal_r)

    @property
    def near_goal_tolerance(self) -> tuple[float, float]:
        """``(translation [m], rotation [deg])`` of a ``near_goal`` fixed point."""
        return (self.near_goal_translation_tol, self.near_goal_rotation_tol)

    def stall_iterations(self, law: ServoLaw) -> int:
        """Iterations of the stagnation window for ``law`` (0: off)."""
        gain = rules.slowest_gain(rules.gain_parameters(law.gain))
        if (
            self.stall_window is not None
            and self.stall_window > self.max_iterations * gain * self.dt
        ):
            # longer than the budget (a gain of 1e-300): it never completes, so it is capped
            # there, the same verdicts in memory bounded by the budget
            return self.max_iterations + 1
        return rules.stall_iterations(gain, self.dt, self.stall_window)

    def servo_step(self, goal: Goal, law: ServoLaw, intrinsics: Intrinsics) -> ServoStep:
        """The :class:`~legvs.loop.step.ServoStep` of one run with these settings."""
        return ServoStep(
            goal,
            law,
            intrinsics,
            self.feature_tol,
            self.settle_iterations or 1,
            self.divergence,
            self.stall_iterations(law),
            self.stall_change,
        )


def run_loop(
    backend: Backend,
    goal: Goal,
    law: ServoLaw,
    config: RunConfig,
    on_iteration: Callable[[int, Observation], None] | None = None,
    floor: float | None = None,
) -> Trajectory:
    """Run the servo loop until a fixed point, loss, divergence or the iteration budget.

    Never raises from inside the loop: Ctrl-C gives the status ``interrupted`` and an
    exception the status ``failed`` (with its message), and the record is returned.
    The pose errors and the condition numbers of ``L^`` are computed from the record once
    the loop ends (batched), so the loop itself does only what the servo needs.

    Args:
        backend: The simulator (observes, steps), at its start placement.
        goal: The taught goal: bound features, ``s*``, ``L*``, desired pose (:func:`teach`).
        law: Servo law.
        config: Loop settings.
        on_iteration: Called with the iteration index and observation after each record
            (progress bars, video frames).
        floor: The feature floor measured at the goal (:func:`feature_floor`), or None: with
            the error's jitter it sets the match tolerance that names a stop
            (:func:`legvs.loop.status.match_tolerance`).
    """
    features, s_star, L_star, T_wc_star = goal.features, goal.s_star, goal.L_star, goal.T_wc_star
    rec: dict[str, list] = {k: [] for k in ("s", "e", "v", "T", "xy", "L")}
    status, message = "max_iterations", f"{config.max_iterations} iterations without converging"
    expect(T_wc_star is not None, "goal.T_wc_star", "the desired pose (a taught goal)", None)
    goals = backend.goal_poses(T_wc_star)  # the goal and its symmetric equivalents
    at_goal = None
    pose_stop = config.pose_stop
    if pose_stop is not None:

        def at_goal() -> bool:
            et, er = goal_error(backend.T_wc, goals)
            return et < pose_stop[0] and er < pose_stop[1]

    step = config.servo_step(goal, law, backend.intrinsics)
    jitter = 0.0
    extras: dict[str, list[np.ndarray]] = {}
    big = len(features.names()) > RECORD_L_MAX
    start = time.perf_counter()
    try:
        for k in range(config.max_iterations):
            try:
                obs = backend.observe()
                it = step(obs, at_goal)
            except STOPPING_ERRORS as exc:
                status, message = stop_status(exc)
                break
            rec["s"].append(it.value.s)
            rec["e"].append(it.error)
            rec["v"].append(it.v_c)
            rec["T"].append(backend.T_wc.homogeneous)
            rec["xy"].append(obs.xy)
            if big:  # L^T L of L^ only: cond(L^) without k x 6 numbers per iteration
                L_hat = interaction_estimate(it.value.L, goal.L_star, law.interaction)
                rec["L"].append(L_hat.T @ L_hat)
            else:
                rec["L"].append(it.value.L)
            for key, value in backend.record().items():
                extras.setdefault(key, []).append(value)
            if on_iteration is not None:
                on_iteration(k, obs)
            jitter = it.jitter
            if it.verdict is not None:
                status, message = it.verdict, it.message
                break
            backend.step(it.v_c, config.dt)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user"
    except Exception as exc:  # keep what was recorded; the caller reports the failure
        status, message = "failed", f"{type(exc).__name__}: {exc}"
        if isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            # an interrupt re-raised as another error by a library (e.g. while a kernel loads)
            status, message = "interrupted", "interrupted by the user"
    k = len(features.names())
    n = min(len(values) for values in rec.values())  # an exception may cut a row short

    def arr(key: str, shape: tuple[int, ...]) -> np.ndarray:
        return np.array(rec[key][:n]) if n else np.zeros((0, *shape))

    n_pts = len(rec["xy"][0]) if n else 0
    T = arr("T", (4, 4))
    L = arr("L", (6, 6) if big else (k, 6))
    et, er = goal_errors(T, goals)
    match_tol = match_tolerance(config.feature_tol, config.floor_factor, floor, jitter)
    status, message = classify(
        status,
        message,
        float(np.linalg.norm(rec["e"][n - 1])) if n else None,
        match_tol,
        float(et[-1]) if n else None,
        float(er[-1]) if n else None,
        config.goal_tolerance,
        config.near_goal_tolerance,
    )
    if big:  # L^T L was recorded: cond(L^) = sqrt(cond(L^T L))
        condition = np.sqrt(condition_numbers(L))
        L = np.zeros((0, k, 6))
    else:  # L^ of every iteration
        condition = condition_numbers(estimates(L, np.asarray(L_star), law.interaction))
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
        xy_star=np.asarray(goal.xy_star),
        L=L,
        T_wc_star=T_wc_star.homogeneous,
        feature_floor=floor,
        feature_tol=config.feature_tol,
        settle_iterations=config.settle_iterations or 1,
        match_tol=match_tol,
        feature_jitter=jitter,
        stall_iterations=step.stall_window,
        goal_tolerance=config.goal_tolerance,
        near_goal_tolerance=config.near_goal_tolerance,
    )


def estimates(L: np.ndarray, L_star: np.ndarray, which: str) -> np.ndarray:
    """``(n, k, 6)`` ``L^`` of each ``(k, 6)`` of a record's ``(n, k, 6)`` stack."""
    return np.array([interaction_estimate(Li, L_star, which) for Li in L]).reshape(L.shape)


def teach(backend: Backend, features: FeatureSet, placement: object) -> Goal:
    """Teach the goal by showing: place the camera at the goal, observe it without noise.

    Raises:
        TargetLost: when the target is not seen whole at the goal.
    """
    backend.reset(placement)
    goal = bind_goal(features, backend.observe(noisy=False), backend.T_wc)
    backend.goal_xy = goal.xy_star
    return goal


#: Camera displacement used to measure the feature floor, in pixels of image motion.
FLOOR_STEP_PX = 0.25


def feature_floor(
    backend: Backend, goal: Goal, placement: object, step_px: float = FLOOR_STEP_PX
) -> float:
    """How far measured features stray from their linear model at the goal [feature units].

    The camera is moved from the goal by ``+-step_px`` of image motion along each twist
    axis, and each measured ``s`` is compared with ``s* + L* xi``, ``xi`` the displacement
    actually made (from the true poses). The symmetric difference cancels the second-order
    term, so what remains is the measurement's own error under sub-pixel motion: pixel
    quantization of a segmentation, a renderer's texture filtering, rounding. Returns the
    largest residual norm (about 1e-15 for exact projections).

    Args:
        backend: The backend, used at ``placement`` (the goal's) and left there.
        goal: The taught goal.
        placement: The backend's goal placement.
        step_px: Image motion of each displacement [pixel].
    """
    z = float(goal.features.z_star or 1.0)
    d = step_px / backend.intrinsics.py  # normalized image motion
    worst = 0.0
    for j in range(6):
        amplitude = d * z if j < 3 else d  # [m] or [rad] for ~ step_px of image motion
        errors, twists = [], []
        for sign in (1.0, -1.0):
            backend.reset(placement)
            v = np.zeros(6)
            v[j] = sign * amplitude
            backend.step(v, 1.0)
            obs = backend.observe(noisy=False)
            fv = goal.features.evaluate(obs.moments, obs.plane)
            errors.append(fv.error(goal.s_star))
            twists.append(pin.log6(goal.T_wc_star.actInv(backend.T_wc)).vector)
        r = (errors[0] - errors[1]) / 2 - goal.L_star @ (twists[0] - twists[1]) / 2
        worst = max(worst, float(np.linalg.norm(r)))
    backend.reset(placement)
    return worst


def servo_run(
    backend: Backend,
    goal: Goal,
    law: ServoLaw,
    config: RunConfig,
    goal_placement: object,
    start_placement: object,
    on_iteration: Callable[[int, Observation], None] | None = None,
) -> Trajectory:
    """One servo run of a taught goal, the way every entry point runs it (``legvs run``,
    :func:`simulate_kinematic`, :func:`simulate_arm`): the feature floor at the goal
    (:func:`measured_floor`), then :func:`run_loop` from the start placement."""
    floor = measured_floor(backend, goal, config, goal_placement)
    backend.reset(start_placement)
    return run_loop(backend, goal, law, config, on_iteration, floor)


def measured_floor(
    backend: Backend, goal: Goal, config: RunConfig, placement: object
) -> float | None:
    """:func:`feature_floor` at the goal when ``config.floor_factor > 0`` (else None), or None
    when it cannot be measured (the target lost a pixel away from the goal). The backend is
    left at ``placement``."""
    if config.floor_factor <= 0:
        return None
    try:
        return feature_floor(backend, goal, placement)
    except (TargetLost, DegenerateError):  # lost a pixel away from the goal: unknown
        backend.reset(placement)
        return None


def desired_state(
    features: FeatureSet,
    target: Target,
    intrinsics: Intrinsics,
    depth: float = 0.5,
    T_wc_star: pin.SE3 | None = None,
) -> Goal:
    """Bind ``features`` at the desired pose (default: parallel at ``depth``, centred)."""
    T_star = desired_pose(target, depth) if T_wc_star is None else T_wc_star
    cam = FreeFlyingCamera(target, T_star, intrinsics, features.moment_order())
    return teach(cam, features, T_star)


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
    T_star = desired_pose(target, depth) if T_wc_star is None else T_wc_star
    cam = FreeFlyingCamera(target, T_star, intr, features.moment_order(), noise_px, seed)
    goal = teach(cam, features, T_star)
    return servo_run(
        cam, goal, law or ServoLaw(), config or RunConfig(), T_star, T_wc0, on_iteration
    )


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
    from legvs.sim.arm import ArmPlan, ArmSettings
    from legvs.sim.models import World

    arm_plan = ArmPlan.resolve(
        World(sim.camera, sim.target), T_oc_star, start, ArmSettings(sim.arm.description)
    )
    goal = teach(sim, features, arm_plan.goal)
    law, config = law or ServoLaw(), config or RunConfig()
    return servo_run(sim, goal, law, config, arm_plan.goal, arm_plan.start, on_iteration)
