"""The two simulators from one start: how far the rendered arm's path may stray from the
free-flying camera's, derived from the measurement floor, and how far it does.

Both run the same servo law; they differ by what is measured. The free-flying camera sees
exact moments; the arm's rendered frames give the features with an error ``e_k`` whose size
at the goal is the *feature floor* ``f`` (``Trajectory.feature_floor``). In the
goal-relative pose ``x = log6(T_wc*^-1 T_wc)`` (``(6,)``, [m] and [rad]) one iteration of
the free-flying loop is a map ``x_{k+1} = Phi(x_k, s*)``: observe, ``v = -lambda L^+ (s -
s*)``, integrate ``v`` over ``dt``. A measurement error ``e`` acts as a shift of the goal,
``s - s* + e = s - (s* - e)``, so to first order the arm's deviation ``d_k = x'_k - x_k``
obeys::

    d_{k+1} = G_k d_k + B_k e_k,   G_k = dPhi/dx (6 x 6),   B_k = -dPhi/ds* (6 x k)

and, with ``|e_k| <= f`` at every iteration, ::

    |d_k[part]| <= |(G_{k-1} ... G_0 d_0)[part]| + f sum_{j<k} ||(G_{k-1} ... G_{j+1} B_j)[part]||_2

for ``part`` the translation (``[:3]``, [m]) or rotation (``[3:]``, [rad]) rows. ``G`` and
``B`` are taken by central finite differences of the real iteration (:class:`ServoStep` on
the free-flying backend) along the free-flying path, so the law's options, the gain
schedule and the visibility guard are all in them. Near the goal ``G ~ (1 - lambda dt) I``
and the bound settles at ``f / s_min(L*)`` along ``L*``'s weakest direction: the accuracy
limit of ``reports/accuracy.md``. Where the free path passes near a false equilibrium the
products of ``G`` grow: the bound says how much a floor-sized error can be amplified there,
which is where the two simulators can end differently.

The bound is computed twice: from the floor ``f`` alone (what the goal's measurement
allows), and from what the arm did differently, measured along its path: the twist error
``u_k`` (its law on its measurement against the law on the exact one at its pose, plus the
twist its joints did not realise, :func:`measurement_error`), which enters as ``C_k u_k``
with ``C_k = dPhi/dv`` and far from the goal is many times what ``f`` allows.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs import (
    RECORD_L_MAX,
    Backend,
    Goal,
    InputError,
    ServoLaw,
    ServoStep,
    Trajectory,
    load_scenario,
    prepare,
    simulate,
    teach,
)

#: Finite-difference steps: of the pose [m, rad], of ``s*`` [feature units] and of the
#: twist [m/s, rad/s].
POSE_STEP = 1e-6
FEATURE_STEP = 1e-7
TWIST_STEP = 1e-6


def goal_relative(T_wc: npt.ArrayLike, T_wc_star: npt.ArrayLike) -> np.ndarray:
    """``log6(T_wc*^-1 T_wc)`` of each pose: ``(n, 6)`` [m, rad] from ``(n, 4, 4)``."""
    inv = pin.SE3(np.asarray(T_wc_star, dtype=float)).inverse()
    poses = np.asarray(T_wc, dtype=float)
    return np.array([pin.log6(inv * pin.SE3(H)).vector for H in poses]).reshape(-1, 6)


def propagated_bound(
    G: npt.ArrayLike, B: npt.ArrayLike, floor: float, d0: npt.ArrayLike | None = None
) -> np.ndarray:
    """The first-order bound on the deviation of a path whose measurements err by at most
    ``floor``: ``(n, 2)``, translation [m] and rotation [rad] parts (module docstring).

    Args:
        G: ``(n, 6, 6)`` sensitivity of each iteration to the pose; ``B``: ``(n, 6, k)`` to
            an error of the measured features.
        floor: Largest norm of the measurement error ``|e_k|``: one number, or ``(n,)`` one
            for each iteration.
        d0: ``(6,)`` the deviation at the start (default none).

    Row ``k`` bounds the deviation at iteration ``k`` (row 0: ``d0``).
    """
    G, B = np.asarray(G, dtype=float), np.asarray(B, dtype=float)
    n = len(G)
    eps = np.broadcast_to(np.asarray(floor, dtype=float), (n,))
    d = np.zeros(6) if d0 is None else np.asarray(d0, dtype=float)
    out = np.zeros((n, 2))
    Q = np.zeros((0, 6, B.shape[2]))  # G_{k-1} ... G_{j+1} B_j for j < k
    for k in range(n):
        for c, part in enumerate((slice(0, 3), slice(3, 6))):
            spread = np.linalg.norm(Q[:, part, :], ord=2, axis=(1, 2)) @ eps[:k]
            out[k, c] = np.linalg.norm(d[part]) + spread
        Q = np.concatenate([G[k] @ Q, B[k][None]])
        d = G[k] @ d
    return out


def sensitivities(
    backend: Backend,
    goal: Goal,
    law: ServoLaw,
    dt: float,
    T_wc: npt.ArrayLike,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``G_k = dx_{k+1}/dx_k``, ``B_k = -dx_{k+1}/ds*`` and ``C_k = dx_{k+1}/dv`` at each
    pose of a path.

    Central differences of one iteration of the real loop (:class:`ServoStep` then the
    backend's step) at the poses ``T_wc`` ``(n, 4, 4)`` of a noise-free backend (the
    free-flying camera: exact measurements), in goal-relative coordinates. ``C`` is the
    effect of an error ``u`` [m/s, rad/s] added to the twist the law gives.

    Returns:
        ``(n, 6, 6)``, ``(n, 6, k)`` and ``(n, 6, 6)``.
    """
    T_star: pin.SE3 = goal.T_wc_star  # type: ignore[assignment]  # a taught goal has one
    T_star_inv = T_star.inverse()
    k = len(goal.s_star)

    def iterate(x: np.ndarray, s_star: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        backend.reset(T_star * pin.exp6(x))
        rule = ServoStep(dataclasses.replace(goal, s_star=s_star), law, backend.intrinsics, 0.0)
        v_c = rule(backend.observe(noisy=False)).v_c
        backend.step(v_c if u is None else v_c + u, dt)
        return pin.log6(T_star_inv * backend.T_wc).vector

    n = len(np.asarray(T_wc))
    G, B, C = np.zeros((n, 6, 6)), np.zeros((n, 6, k)), np.zeros((n, 6, 6))
    s_star = np.asarray(goal.s_star, dtype=float)
    for i, x in enumerate(goal_relative(T_wc, T_star.homogeneous)):
        for j in range(6):
            h = np.zeros(6)
            h[j] = POSE_STEP
            G[i, :, j] = (iterate(x + h, s_star) - iterate(x - h, s_star)) / (2 * POSE_STEP)
            h[j] = TWIST_STEP
            C[i, :, j] = (iterate(x, s_star, h) - iterate(x, s_star, -h)) / (2 * TWIST_STEP)
        for j in range(k):
            h = np.zeros(k)
            h[j] = FEATURE_STEP
            # an error e on s is the goal moved by -e
            B[i, :, j] = (iterate(x, s_star - h) - iterate(x, s_star + h)) / (2 * FEATURE_STEP)
    return G, B, C


@dataclass(frozen=True)
class PathComparison:
    """The arm's path against the free-flying camera's from one start.

    Attributes:
        arm, free: The two trajectories (the arm's measured, the free-flying camera's exact).
        floor: The arm's feature floor ``f`` at the goal.
        deviation: ``(n, 2)`` ``|x'_k - x_k|``, translation [m] and rotation [rad] parts of
            the goal-relative poses (``n``: the iterations both ran).
        bound: ``(n, 2)`` the first-order bound from ``f`` (:func:`propagated_bound`).
        bound_measured: ``(n, 2)`` the bound from the twist error measured along the path,
            ``sum_j ||(G ... G C_j)[part]|| |u_j|`` (:func:`propagated_bound` with ``C``).
        twist_error: ``(n,)`` ``|u_k|``, the arm's twist error along its path: its law's
            twist against the exact one at the same pose, plus the twist it did not realise
            (columns 1 and 2 of ``error_parts``) [m/s, rad/s].
        error_parts: ``(n, 3)`` :func:`measurement_error`.
        error: ``(n,)`` ``|s - s*|`` of the free-flying path.
    """

    arm: Trajectory
    free: Trajectory
    floor: float
    deviation: np.ndarray
    bound: np.ndarray
    bound_measured: np.ndarray
    twist_error: np.ndarray
    error_parts: np.ndarray
    error: np.ndarray

    def within(self, measured: bool = False) -> np.ndarray:
        """``(n,)`` whether both parts of the deviation are within :attr:`bound` (or
        :attr:`bound_measured`)."""
        bound = self.bound_measured if measured else self.bound
        return np.all(self.deviation <= bound, axis=1)


def compare_paths(path: str, overrides: Sequence[str] = ()) -> PathComparison:
    """Run a scenario on the arm (``robot.mode: kinematic``, no noise) and on the
    free-flying camera from the same start, and bound the arm's deviation by its floor.

    Args:
        path: A scenario file with the arm (``backend: mujoco``), a target of points or a
            printed region (not a scene: the free-flying camera renders those, and finite
            differences of rendered frames measure nothing), a start given as a pose.
        overrides: ``--set`` overrides (``key=value``) for both runs.

    Raises:
        InputError: another backend, a scene, a start given as joint angles, a feature set
            whose ``L`` is not recorded, or runs that stop before their first iteration.
    """
    common = [*overrides, "noise.pixel_sigma=0", "noise.frame_sigma=0", "output.plots=false"]
    sc_arm = load_scenario(path, [*common, "robot.mode=kinematic"])
    if sc_arm.backend != "mujoco":
        raise InputError(f"{path}: backend: expected mujoco (the arm), got {sc_arm.backend!r}")
    if sc_arm.start.joints is not None:
        raise InputError(f"{path}: start.joints: expected a start pose (start.translation, "
                         "start.rpy_deg) both simulators can take, got joint angles")  # fmt: skip
    exp = prepare(load_scenario(path, [*common, "backend=kinematic"]), path)
    if exp.target.fills_view:
        raise InputError(
            f"{path}: target.kind: expected points or a printed region, got a scene "
            "(rendered on both simulators: nothing exact to compare with)"
        )
    if len(exp.features.names()) > RECORD_L_MAX:
        raise InputError(f"{path}: features: expected a set of at most {RECORD_L_MAX} "
                         "features (whose L the record keeps), got "
                         f"{len(exp.features.names())}")  # fmt: skip
    arm = simulate(prepare(sc_arm, path))
    free = simulate(exp)
    n = min(arm.iterations, free.iterations)
    if n < 1 or arm.feature_floor is None:
        raise InputError(
            f"{path}: expected both runs to measure a floor and servo, got {arm.iterations} "
            f"iterations on the arm ({arm.status}: {arm.message}) and {free.iterations} on "
            f"the free-flying camera ({free.status})"
        )
    backend = exp.plan.build(exp.features.moment_order())
    try:
        goal = teach(backend, exp.features, exp.plan.goal)
        G, B, C = sensitivities(backend, goal, exp.law, exp.config.dt, free.T_wc[:n])
        x_arm = goal_relative(arm.T_wc[:n], arm.T_wc_star)
        x_free = goal_relative(free.T_wc[:n], free.T_wc_star)
        d = x_arm - x_free
        floor = float(arm.feature_floor)
        parts = measurement_error(arm, backend, goal, exp.law, exp.config.dt, n)
    finally:
        backend.close()
    twist = parts[:, 1] + parts[:, 2]
    return PathComparison(
        arm=arm,
        free=free,
        floor=floor,
        deviation=np.c_[np.linalg.norm(d[:, :3], axis=1), np.linalg.norm(d[:, 3:], axis=1)],
        bound=propagated_bound(G, B, floor, d[0]),
        bound_measured=propagated_bound(G, C, twist, d[0]),
        twist_error=twist,
        error_parts=parts,
        error=np.linalg.norm(free.error[:n], axis=1),
    )


def measurement_error(
    arm: Trajectory, backend: Backend, goal: Goal, law: ServoLaw, dt: float, n: int
) -> np.ndarray:
    """``(n, 3)`` what the arm did differently from the exact law at each of its first ``n``
    iterations (``docs/derivations.md`` section 8):

    0. ``|e_s|``: the arm's measured ``s' - s*'`` minus the exact ``s - s*`` at the same
       goal-relative pose, each about its own goal (a constant bias of the rendering
       cancels) [feature units];
    1. ``|v' - v|``: the arm's twist (its law on its measured ``s``, ``L``) against the
       twist the law gives on the exact measurement at the same pose
       (:class:`legvs.ServoStep`: the same pseudo-inverse, damping, visibility
       guard and saturation) [m/s, rad/s, one Euclidean norm];
    2. ``|r|``: what the arm did not realise of its twist, ``r = log6(T_k^-1 T_{k+1}) / dt -
       v'_k`` (its joint velocities are held over ``dt``; 0 at the last iteration)
       [m/s, rad/s].

    Columns 1 and 2 bound the twist error ``u_k`` the arm's path is driven by.

    Args:
        arm: The arm's trajectory.
        backend: The free-flying camera (exact measurements), moved by this function.
        goal: The free-flying camera's taught goal (exact ``s*``, ``L*``).
        law: The servo law both ran; dt: its period [s].
        n: How many iterations, at most ``arm.iterations``.

    Raises:
        InputError: ``n`` beyond the record.
    """
    if not 0 <= n <= arm.iterations:
        raise InputError(f"n: expected at most the {arm.iterations} recorded iterations, got {n}")
    T_star: pin.SE3 = goal.T_wc_star  # type: ignore[assignment]  # a taught goal has one
    out = np.zeros((n, 3))
    for k, x in enumerate(goal_relative(arm.T_wc[:n], arm.T_wc_star)):
        backend.reset(T_star * pin.exp6(x))
        exact = ServoStep(goal, law, backend.intrinsics, 0.0)(backend.observe(noisy=False))
        out[k, 0] = np.linalg.norm(arm.error[k] - exact.error)
        out[k, 1] = np.linalg.norm(arm.v_c[k] - exact.v_c)
        if k + 1 < len(arm.T_wc):
            step = pin.SE3(arm.T_wc[k]).inverse() * pin.SE3(arm.T_wc[k + 1])
            out[k, 2] = np.linalg.norm(pin.log6(step).vector / dt - arm.v_c[k])
    return out
