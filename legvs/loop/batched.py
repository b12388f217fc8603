"""The free-flying servo loop for many runs in one compiled call (sweeps, basin maps).

:func:`run_batch` is :func:`legvs.loop.runner.run_loop` with a
:class:`~legvs.sim.kinematic.FreeFlyingCamera`, compiled whole: for each start it projects
the target (:func:`~legvs.sim.kinematic.view`), takes the point moments
(:func:`~legvs.moments.geometric.power_sums`), evaluates the bound feature set's own kernel
(:meth:`~legvs.features.base.FeatureSet.compiled`, through :func:`set_features`: values
and exact ``L_s`` on jets; numba compiles one loop per feature kernel, with that kernel
only), solves
the servo law with the same normal-equations kernel as :func:`~legvs.core.linalg.damped_solve`,
applies the rules of :class:`legvs.loop.step.ServoStep` (the same compiled
:mod:`legvs.control.rules`: gain, ``L^``, saturation, verdicts, stagnation), and
integrates the pose exactly (the same compiled :func:`~legvs.core.geometry.exp6` and
:func:`~legvs.core.geometry.compose` as :func:`legvs.core.geometry.integrate`). Nothing is
recorded per iteration but the twist (for the sweep's velocity-noise column), so memory is
``chunk x max_iterations x 6`` doubles per call (256 runs x 1,500 iterations: 18 MB).

:func:`simulate_batch` binds the goal once, runs starts in chunks and yields one
:class:`BatchRun` per start, whose status and message come from the same
:func:`legvs.loop.status.classify` as single runs, with pose errors from
:func:`legvs.loop.status.goal_errors`. Results equal :func:`legvs.loop.runner.simulate_kinematic` to
rounding (``tests/loop/test_batched.py``).

Not covered (:func:`batchable`, the one rule; the caller falls back to the single-run
loop): image noise, region targets (polygon moments are not compiled), pseudo-inverses but
the damped one, the visibility guard. A run whose normal
equations are singular (``L^`` rank deficient, no damping), or a chunk in which a feature
kernel raises (e.g. ``alpha`` of an isotropic image), is rerun with the single-run loop.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.control.law import ServoLaw
from legvs.control.rules import (
    CONVERGED,
    DIVERGED,
    INTERACTION_CODES,
    STAGNATED,
    choose_interaction,
    gain_parameters,
    limits_of,
    saturation_scale,
    scheduled_gain,
    settle_count,
    stagnation,
    verdict,
)
from legvs.core.geometry import compose, exp6, inverse_pose
from legvs.core.jet import Workspace
from legvs.core.kernel import kernel
from legvs.core.linalg import normal_equations_solve
from legvs.errors import InputError
from legvs.features.base import FeatureSet
from legvs.features.dispatch import KernelRef, set_features
from legvs.loop.runner import (
    DEFAULT_INTRINSICS,
    RunConfig,
    Trajectory,
    measured_floor,
    simulate_kinematic,
    teach,
)
from legvs.loop.status import classify, goal_errors, match_tolerance
from legvs.loop.step import stagnated_message
from legvs.moments.geometric import power_sums
from legvs.sim.kinematic import FreeFlyingCamera, view
from legvs.targets import Target, desired_pose, target_kind
from legvs.targets.poses import equivalent_goals

#: Runs per compiled call (bounds the twist history: chunk x max_iterations x 6 doubles).
CHUNK = 256

# end codes of the compiled loop
(_CONVERGED, _MAX_IT, _BEHIND, _EDGE_ON, _OUT_OF_VIEW, _DEGENERATE, _GREW, _STAGNATED,
 _FALLBACK) = range(9)  # fmt: skip


def pack(fs: FeatureSet) -> tuple[KernelRef, tuple[object, ...], Workspace | None] | None:
    """``(kernel, params, ws)`` of a bound set for :func:`~legvs.features.dispatch.set_features`
    (:meth:`~legvs.features.base.FeatureSet.batch_args`: every set with a kernel, registered
    or not), or None for a set that says it cannot batch (``batched = False``, e.g. a
    :class:`~legvs.features.base.FrameFeatureSet`): the caller then runs it unbatched.

    numba compiles :func:`run_batch` once per kernel, with that kernel only, and caches it on
    disk under the kernel's name (:mod:`legvs.features.dispatch`: a kernel passed as an
    argument would be typed by its address, and the cache would miss in every new process).
    """
    if not fs.batched:
        return None
    return fs.batch_args()


@kernel
def _copy44(src: np.ndarray, dst: np.ndarray) -> None:
    # element by element: an array assigned to a slice compiles numba's shape-mismatch
    # error path (string formatting), seconds per kernel that uses it
    for i in range(4):
        for j in range(4):
            dst[i, j] = src[i, j]


@kernel
def _norm(x: np.ndarray) -> float:
    s = 0.0
    for v in x:
        s += v * v
    return math.sqrt(s)


@kernel(eager=True)
def run_batch(
    H0: np.ndarray,
    p_w: np.ndarray,
    intr: np.ndarray,
    box: np.ndarray,
    order: int,
    packed: tuple,
    a_star: float,
    z_star: float,
    s_star: np.ndarray,
    L_star: np.ndarray,
    angles: np.ndarray,
    gain: np.ndarray,
    interaction: int,
    damping: float,
    limits: np.ndarray,
    dt: float,
    max_iterations: int,
    stops: np.ndarray,
    stall: int,
    pose_tol: np.ndarray,
    goals: np.ndarray,
    goal_tol: np.ndarray,
    dense: bool,
) -> tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
]:
    """Servo ``B`` free-flying cameras from ``H0`` (``(B, 4, 4)``) until each stops.

    The loop of :func:`legvs.loop.runner.run_loop` with the rules of
    :class:`legvs.loop.step.ServoStep` (:mod:`legvs.control.rules`, in the same order).

    Args:
        packed: :func:`pack` of the bound feature set (numba compiles one loop per kernel,
            each with that kernel only).
        gain: ``(4,)`` :func:`legvs.control.rules.gain_parameters`.
        interaction: :data:`legvs.control.rules.INTERACTION_CODES` of ``L^``.
        limits: ``(2,)`` :func:`legvs.control.rules.limits_of`.
        stops: ``(4,)`` ``feature_tol``, ``settle`` iterations, ``divergence`` and
            ``stall_change``.
        stall: Iterations of the stagnation window (0: none).
        pose_tol: ``(2,)`` pose stopping rule [m], [deg], ``<= 0`` for none.
        goals: ``(G, 4, 4)`` equivalent goal poses.
        goal_tol: ``(2,)`` the goal tolerance [m], [deg] (:func:`legvs.loop.status.classify`).
        dense: Whether ``m`` are region moments (False: this loop projects points), passed
            by the caller rather than written here: a constant would type as
            ``Literal[bool]`` and make numba compile every feature kernel a second time for
            this loop, instead of reusing the overloads single runs compile (``bool``, and
            the set's workspace: :meth:`~legvs.features.base.FeatureSet.workspace`).

    Returns:
        ``(code, iterations, error_norm, H_last, bad, v_hist, jitter, entered)``: end code
        per run, recorded iterations, last recorded ``|s - s*|``, last recorded pose
        ``(B, 4, 4)``, ``(B, k)`` non-finite feature rows (degenerate ends), twists
        ``(B, max_iterations, 6)``, the error's jitter over the last stagnation window, and
        one past the last recorded iteration outside the goal tolerance (the run's
        :meth:`~legvs.loop.trajectory.Trajectory.goal_iteration` where it ends inside).
    """
    B = H0.shape[0]
    k = s_star.shape[0]
    feature_tol, settle, divergence, change = stops[0], int(stops[1]), stops[2], stops[3]
    code = np.full(B, _MAX_IT, dtype=np.int64)
    iters = np.zeros(B, dtype=np.int64)
    enorm = np.full(B, np.nan)
    jitter = np.zeros(B)
    entered = np.zeros(B, dtype=np.int64)
    H_last = np.zeros((B, 4, 4))
    bad = np.zeros((B, k), dtype=np.bool_)
    v_hist = np.zeros((B, max_iterations, 6))
    plane = np.empty(3)
    Lh = np.empty((k, 6))
    Lc = np.empty((k, 6))
    e = np.empty(k)
    e_prev = np.empty(k)
    e_prev2 = np.empty(k)
    Hp = np.empty((1, 4, 4))
    nu = np.empty(6)
    history = np.empty((2, stall))
    # reused by every iteration (each new array costs about 40 ns): the solve's temporaries
    # (the features kernel's are in its workspace, packed[2]), the camera pose (two,
    # swapped), its inverse and exp6(v dt)
    work = np.empty((2 * 6 + 3, 6))
    poses = np.empty((4, 4, 4))
    H_cw, E = poses[2], poses[3]
    for b in range(B):
        H, H_next = poses[0], poses[1]
        _copy44(H0[b], H)
        e0 = -1.0
        below = 0
        for it in range(max_iterations):
            xy, plane, d, z_min, inside = view(inverse_pose(H, H_cw), p_w, intr, box)
            if z_min <= 1e-6:
                code[b] = _BEHIND
                break
            if abs(d) < 1e-12:
                code[b] = _EDGE_ON
                break
            if not inside:
                code[b] = _OUT_OF_VIEW
                break
            m = power_sums(xy, order)
            out, finite = set_features(
                m, dense, plane, a_star, z_star, packed[0], packed[1], packed[2]
            )
            if not finite:
                for i in range(k):
                    for j in range(7):
                        if not math.isfinite(out[i, j]):
                            bad[b, i] = True
                code[b] = _DEGENERATE
                break
            for i in range(k):
                e[i] = out[i, 0] - s_star[i]
                if angles[i]:
                    e[i] = -((-e[i] + math.pi) % (2.0 * math.pi) - math.pi)
                for j in range(6):
                    Lc[i, j] = out[i, 1 + j]
            ne = _norm(e)
            lam = scheduled_gain(gain, ne)
            choose_interaction(Lc, L_star, interaction, Lh)
            x, ok = normal_equations_solve(Lh, e, damping, work)
            if not ok:
                code[b] = _FALLBACK
                break
            v = x
            v *= -lam  # in place (x is not used again)
            scale = saturation_scale(v, limits)
            if scale < 1.0:
                v *= scale
            if e0 < 0:
                e0 = ne
            below = settle_count(below, ne, feature_tol)
            bend2 = 0.0  # |e_t - 2 e_(t-1) + e_(t-2)|^2, as ServoStep
            if it > 1:
                for i in range(k):
                    d2 = e[i] - 2.0 * e_prev[i] + e_prev2[i]
                    bend2 += d2 * d2
            for i in range(k):
                e_prev2[i] = e_prev[i]
                e_prev[i] = e[i]
            stagnant, jit = stagnation(history, it, ne, bend2, change)
            iters[b] = it + 1
            enorm[b] = ne
            jitter[b] = jit
            _copy44(H, H_last[b])
            for j in range(6):
                v_hist[b, it, j] = v[j]
            _copy44(H, Hp[0])
            et, er = goal_errors(Hp, goals)
            if not (et[0] < goal_tol[0] and er[0] < goal_tol[1]):
                entered[b] = it + 1
            at_goal = False
            if pose_tol[0] > 0 and below < settle:
                at_goal = et[0] < pose_tol[0] and er[0] < pose_tol[1]
            end = verdict(ne, e0, below, settle, at_goal, divergence, stagnant)
            if end == CONVERGED:
                code[b] = _CONVERGED
                break
            if end == DIVERGED:
                code[b] = _GREW
                break
            if end == STAGNATED:
                code[b] = _STAGNATED
                break
            for j in range(6):
                nu[j] = v[j] * dt  # v dt, as legvs.core.geometry.integrate
            H, H_next = compose(H, exp6(nu, E), H_next), H
    return code, iters, enorm, H_last, bad, v_hist, jitter, entered


@dataclass(frozen=True)
class BatchRun:
    """One run of a batch: what :meth:`legvs.loop.trajectory.Trajectory.summary` reports,
    and its twists.

    Attributes:
        status, message: As :func:`legvs.loop.runner.run_loop` names them.
        iterations: Recorded iterations.
        final_feature_error: Last recorded ``|s - s*|`` (None when nothing was recorded).
        final_translation_error_m, final_rotation_error_deg: Of the last recorded pose, to
            the nearest equivalent goal.
        T_wc: ``(4, 4)`` last recorded pose.
        v_c: ``(iterations, 6)`` twists [m/s, rad/s].
        goal_iteration: :meth:`legvs.loop.trajectory.Trajectory.goal_iteration`;
            goal_time_s: its time [s] (None where the run ends outside the goal tolerance).
    """

    status: str
    message: str
    iterations: int
    final_feature_error: float | None
    final_translation_error_m: float | None
    final_rotation_error_deg: float | None
    T_wc: np.ndarray
    v_c: np.ndarray
    goal_iteration: int | None = None
    goal_time_s: float | None = None

    def summary(self) -> dict[str, object]:
        """The keys of :meth:`legvs.loop.trajectory.Trajectory.summary` a batched run knows."""
        return {
            "status": self.status,
            "message": self.message,
            "iterations": self.iterations,
            "final_feature_error": self.final_feature_error,
            "final_translation_error_m": self.final_translation_error_m,
            "final_rotation_error_deg": self.final_rotation_error_deg,
            "goal_iteration": self.goal_iteration,
            "goal_time_s": self.goal_time_s,
        }


def batchable(
    backend: str, kind: str, pseudo_inverse: str, noise_px: float, visibility: bool
) -> bool:
    """The one rule of what the batched loop runs: the free-flying camera (``kinematic``,
    which this loop is), a kind whose moments this loop takes (its projected points'
    power sums: :attr:`~legvs.targets.base.Target.batched`), the damped pseudo-inverse, no
    image noise and no visibility guard."""
    return (
        backend == "kinematic"
        and target_kind(kind).batched
        and pseudo_inverse == "damped"
        and noise_px == 0.0
        and not visibility
    )


def supported(target: Target, law: ServoLaw, noise_px: float) -> bool:
    """:func:`batchable` of a free-flying run of ``target`` with ``law``."""
    return batchable(
        "kinematic", target.kind, law.pseudo_inverse, noise_px, law.visibility is not None
    )


def simulate_batch(
    features: FeatureSet,
    target: Target,
    starts: Sequence[pin.SE3],
    law: ServoLaw | None = None,
    config: RunConfig | None = None,
    intrinsics: Intrinsics | None = None,
    depth: float = 0.5,
    T_wc_star: pin.SE3 | None = None,
    chunk: int = CHUNK,
) -> Iterator[BatchRun]:
    """Noise-free :func:`~legvs.loop.runner.simulate_kinematic` from each start, in compiled chunks.

    Args:
        features: An unbound feature set (bound here once at the desired pose).
        target: The planar target.
        starts: Start camera poses in the world (target) frame.
        law, config, intrinsics, depth, T_wc_star: As for ``simulate_kinematic``.
        chunk: Runs per compiled call (memory: ``chunk x max_iterations x 48`` bytes).

    Yields:
        One :class:`BatchRun` per start, in order.

    Raises:
        LegvsError: what binding the goal raises (e.g. a feature undefined at the goal).
    """
    law = law or ServoLaw()
    config = config or RunConfig()
    intr = intrinsics or DEFAULT_INTRINSICS
    T_star = desired_pose(target, depth) if T_wc_star is None else T_wc_star
    cam = FreeFlyingCamera(target, T_star, intr, features.moment_order())
    goal = teach(cam, features, T_star)
    floor = measured_floor(cam, goal, config, T_star)  # as servo_run measures it
    goals = equivalent_goals(goal.T_wc_star, target.points, k=target.symmetry_order())
    fs, s_star, L_star = goal.features, goal.s_star, goal.L_star
    packed = pack(fs) if supported(target, law, 0.0) else None
    if packed is None:
        for T0 in starts:
            yield _single(features, target, T0, law, config, intr, depth, goal.T_wc_star)
        return
    names, angles = fs.names(), np.array(fs.angles(), dtype=np.bool_)
    gain = gain_parameters(law.gain)
    limits = limits_of(law.max_linear, law.max_angular)
    stops = np.array(
        [config.feature_tol, config.settle_iterations or 1, config.divergence, config.stall_change]
    )
    pose_tol = np.zeros(2) if config.pose_stop is None else np.array(config.pose_stop)
    goal_tol = np.array(config.goal_tolerance, dtype=float)
    box = intr.view_box()
    starts = list(starts)
    stall = config.stall_iterations(law)
    for lo in range(0, len(starts), max(chunk, 1)):
        part = starts[lo : lo + chunk]
        H0 = np.ascontiguousarray([T.homogeneous for T in part])
        try:
            code, iters, enorm, H_last, bad, v_hist, jitter, entered = run_batch(
                H0, target.points_3d, *box, fs.moment_order(), packed, float(fs.a_star),
                float(fs.z_star), np.ascontiguousarray(s_star), np.ascontiguousarray(L_star),
                angles, gain, INTERACTION_CODES[law.interaction], float(law.damping),
                limits, float(config.dt), int(config.max_iterations), stops, stall, pose_tol,
                goals, goal_tol, bool(target.dense),
            )  # fmt: skip
        except Exception:  # a feature kernel raised (e.g. DegenerateError): run them one by one
            for T0 in part:
                yield _single(features, target, T0, law, config, intr, depth, goal.T_wc_star)
            continue
        et, er = goal_errors(H_last, goals)
        for b, T0 in enumerate(part):
            c, n = int(code[b]), int(iters[b])
            if c == _FALLBACK:
                yield _single(features, target, T0, law, config, intr, depth, goal.T_wc_star)
                continue
            message = _message(c, n, float(enorm[b]), config, fs.name, names, bad[b], stall)
            fe = float(enorm[b]) if n else None
            tt, rr = (float(et[b]), float(er[b])) if n else (None, None)
            match = match_tolerance(config.feature_tol, config.floor_factor, floor, jitter[b])
            status, message = classify(
                _STATUS[c], message, fe, match, tt, rr, config.goal_tolerance,
                config.near_goal_tolerance,
            )  # fmt: skip
            # inside the goal tolerance at the end (classify's test): since ``entered``
            reached = n > 0 and tt < config.goal_tolerance[0] and rr < config.goal_tolerance[1]
            settled = int(entered[b]) if reached else None
            yield BatchRun(
                status, message, n, fe, tt, rr, H_last[b].copy(), v_hist[b, :n].copy(),
                settled, None if settled is None else settled * float(config.dt),
            )  # fmt: skip


_STATUS = {
    _CONVERGED: "converged",
    _MAX_IT: "max_iterations",
    _BEHIND: "target_lost",
    _EDGE_ON: "target_lost",
    _OUT_OF_VIEW: "target_lost",
    _DEGENERATE: "diverged",
    _GREW: "diverged",
    _STAGNATED: "stagnated",
}


def _message(
    code: int,
    n: int,
    norm_e: float,
    config: RunConfig,
    set_name: str,
    names: tuple[str, ...],
    bad: np.ndarray,
    stall: int,
) -> str:
    """The message :func:`legvs.loop.runner.run_loop` gives for the same end."""
    if code == _CONVERGED:
        return f"converged after {n} iterations"
    if code == _MAX_IT:
        return f"{config.max_iterations} iterations without converging"
    if code == _BEHIND:
        return "target behind the camera"
    if code == _EDGE_ON:
        return "camera centre on the target plane (target seen edge-on)"
    if code == _OUT_OF_VIEW:
        return "target left the field of view"
    if code == _DEGENERATE:
        wrong = [name for name, b in zip(names, bad, strict=True) if b]
        return (
            f"feature set {set_name!r}: features {wrong} are undefined at this "
            "configuration (degenerate moments)"
        )
    if code == _GREW:
        return f"feature error grew to {norm_e:.3g}"
    if code == _STAGNATED:
        return stagnated_message(n, norm_e, stall)
    raise InputError(f"batched loop: expected an end code in 0..7, got {code}")


def _from_trajectory(tr: Trajectory) -> BatchRun:
    s = tr.summary()
    T = tr.T_wc[-1] if tr.iterations else np.full((4, 4), np.nan)
    return BatchRun(
        str(s["status"]),
        str(s["message"]),
        int(s["iterations"]),
        s["final_feature_error"],
        s["final_translation_error_m"],
        s["final_rotation_error_deg"],
        np.asarray(T),
        tr.v_c,
        s["goal_iteration"],
        s["goal_time_s"],
    )


def _single(
    features: FeatureSet,
    target: Target,
    T0: pin.SE3,
    law: ServoLaw,
    config: RunConfig,
    intr: Intrinsics,
    depth: float,
    T_star: pin.SE3,
) -> BatchRun:
    tr = simulate_kinematic(features, target, T0, law, config, intr, depth, 0.0, 0, T_star)
    return _from_trajectory(tr)
