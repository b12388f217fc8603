"""The closed servo loop: a :class:`Goal`, a backend, a servo law -> a :class:`Trajectory`.

The loop is backend-agnostic (:class:`legvs.sim.base.Backend`): a backend observes
(``Observation``: image points, plane, moments) and applies a camera twist for one
period. Each iteration is the one servo step of :class:`legvs.loop.step.ServoStep`
(features, law, stopping rules), then the backend's step; everything is recorded. The goal
is taught by showing (:func:`teach`); :func:`servo_run` is a whole run as every entry point
runs it (the floor-based stopping rule, then the loop).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.control.law import ServoLaw, interaction_estimate
from legvs.core.linalg import condition_numbers
from legvs.errors import DegenerateError, TargetLost, expect
from legvs.features.base import FeatureSet
from legvs.loop.status import classify, goal_error, goal_errors, goal_tolerance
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
        rotation_tol: ... and this [deg] (both must be set to be used).
        divergence: Diverged when ``|e|`` exceeds this multiple of the initial ``|e|``.
        goal_translation_tol, goal_rotation_tol: Goal tolerances [m], [deg] of
            :func:`legvs.loop.status.classify` (None: the backend's default).
        floor_factor: The stopping tolerance is ``max(feature_tol, floor_factor * floor)``,
            ``floor`` the measured feature floor of the backend and target at the goal
            (:func:`feature_floor`); 0 keeps ``feature_tol`` alone.
        settle_iterations: Converged once ``|s - s*| < feature_tol`` has held for this many
            consecutive iterations (None or 1: at the first crossing). With a tolerance set
            by a measured floor, one crossing is not the goal: the error is still
            decreasing, and measurement jitter can dip below the tolerance; None lets
            :func:`legvs.runs.experiment.simulate` choose :func:`settle_iterations` then.
    """

    dt: float = 1.0 / 30.0
    max_iterations: int = 1500
    feature_tol: float = 1e-6
    translation_tol: float | None = None
    rotation_tol: float | None = None
    divergence: float = 100.0
    goal_translation_tol: float | None = None
    goal_rotation_tol: float | None = None
    floor_factor: float = 3.0
    settle_iterations: int | None = None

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


def run_loop(
    backend: Backend,
    goal: Goal,
    law: ServoLaw,
    config: RunConfig,
    on_iteration: Callable[[int, Observation], None] | None = None,
) -> Trajectory:
    """Run the servo loop until convergence, loss, divergence or the iteration budget.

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
    """
    features, s_star, L_star, T_wc_star = goal.features, goal.s_star, goal.L_star, goal.T_wc_star
    rec: dict[str, list] = {k: [] for k in ("s", "e", "v", "T", "xy", "L")}
    status, message = "max_iterations", f"{config.max_iterations} iterations without converging"
    expect(T_wc_star is not None, "goal.T_wc_star", "the desired pose (a taught goal)", None)
    goals = backend.goal_poses(T_wc_star)  # the goal and its symmetric equivalents
    at_goal = None
    if config.translation_tol is not None and config.rotation_tol is not None:

        def at_goal() -> bool:
            et, er = goal_error(backend.T_wc, goals)
            return et < config.translation_tol and er < config.rotation_tol  # type: ignore[operator]

    step = ServoStep(
        goal,
        law,
        backend.intrinsics,
        config.feature_tol,
        config.settle_iterations or 1,
        config.divergence,
    )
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
    status, message = classify(
        status,
        message,
        float(np.linalg.norm(rec["e"][n - 1])) if n else None,
        config.feature_tol,
        float(et[-1]) if n else None,
        float(er[-1]) if n else None,
        goal_tolerance(
            backend.goal_tolerance, config.goal_translation_tol, config.goal_rotation_tol
        ),
    )
    if big:  # L^T L was recorded: cond(L^) = sqrt(cond(L^T L))
        condition = np.sqrt(condition_numbers(L))
        L = np.zeros((0, k, 6))
    else:  # L^ of every iteration; "desired" is the one L*, repeated
        L_hat = np.broadcast_to(
            interaction_estimate(L, np.asarray(L_star), law.interaction), L.shape
        )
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
        xy_star=np.asarray(goal.xy_star),
        L=L,
        T_wc_star=T_wc_star.homogeneous,
    )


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


def stopping_rule(
    backend: Backend, goal: Goal, law: ServoLaw, config: RunConfig, placement: object
) -> tuple[RunConfig, float | None]:
    """The loop settings a run servoes with, and the feature floor measured for them.

    With ``config.floor_factor > 0`` the floor of the backend and target at the goal is
    measured (:func:`feature_floor`); where ``floor_factor x floor`` exceeds
    ``feature_tol``, it becomes the stopping tolerance, and the run waits below it for
    ``settle_iterations`` (given, else :func:`settle_iterations`). A floor that cannot be
    measured (the target lost a pixel away from the goal) leaves the settings as they are.

    Args:
        backend: The backend, at any placement (left at ``placement``).
        goal: The taught goal.
        law: The servo law (its gain at the goal sets the wait).
        config: The loop settings asked for.
        placement: The backend's goal placement.
    """
    if config.floor_factor <= 0:
        return config, None
    try:
        floor = feature_floor(backend, goal, placement)
    except (TargetLost, DegenerateError):  # lost a pixel away from the goal: unknown
        return config, None
    if config.floor_factor * floor <= config.feature_tol:
        return config, floor
    settle = config.settle_iterations
    if settle is None:
        settle = settle_iterations(config.floor_factor, law.gain_at_goal, config.dt)
    tol = config.floor_factor * floor
    return dataclasses.replace(config, feature_tol=tol, settle_iterations=settle), floor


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
    :func:`simulate_kinematic`, :func:`simulate_arm`): the stopping rule
    (:func:`stopping_rule`), then :func:`run_loop` from the start placement; the record
    carries the floor, the tolerance and the settling used."""
    config, floor = stopping_rule(backend, goal, law, config, goal_placement)
    backend.reset(start_placement)
    tr = run_loop(backend, goal, law, config, on_iteration)
    return dataclasses.replace(
        tr,
        feature_floor=floor,
        feature_tol=config.feature_tol,
        settle_iterations=config.settle_iterations or 1,
    )


def settle_iterations(floor_factor: float, gain_at_goal: float, dt: float) -> int:
    """Iterations the error must stay below ``floor_factor x floor`` before converged.

    Near the goal the error decreases as ``e(t) = e(0) exp(-lambda t)`` (``lambda`` the gain
    at ``|e| = 0``): from ``floor_factor x floor`` it reaches the floor itself after
    ``ln(floor_factor) / lambda`` seconds. Waiting that long below the tolerance brings
    the deterministic part of the error down to the floor, where only the measurement's
    jitter is left; a jitter spike above the tolerance restarts the count.

    Args:
        floor_factor: Tolerance over floor (> 1 for any wait).
        gain_at_goal: ``lambda(0)`` [1/s].
        dt: Control period [s].
    """
    if floor_factor <= 1.0:
        return 1
    return max(1, math.ceil(math.log(floor_factor) / (gain_at_goal * dt)))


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
    from legvs.sim.arm import ArmSettings, plan
    from legvs.sim.models import World

    arm_plan = plan(
        World(sim.camera, sim.target), T_oc_star, start, ArmSettings(sim.arm.description)
    )
    goal = teach(sim, features, arm_plan.goal)
    law, config = law or ServoLaw(), config or RunConfig()
    return servo_run(sim, goal, law, config, arm_plan.goal, arm_plan.start, on_iteration)
