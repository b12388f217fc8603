"""The two simulators from one start: how far the rendered arm's path may stray from the
free-flying camera's, derived from the measurement floor, and how far it does.

Both run the same servo law; they differ by what is measured. The free-flying camera sees
exact moments; the arm's rendered frames give the features with an error ``e_k`` whose size
at the goal is the *feature floor* ``f`` (:func:`legvs.loop.runner.feature_floor`). In the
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
allows), and from the arm's error measured along its path (:func:`measurement_error`: the
error of its ``s``, of its ``L`` times the remaining error, and of its realisation of the
twist), which far from the goal is many times ``f``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.control.law import ServoLaw
from legvs.errors import InputError
from legvs.loop.runner import teach
from legvs.loop.step import Goal, ServoStep
from legvs.loop.trajectory import Trajectory

#: Finite-difference steps: of the pose [m, rad] and of ``s*`` [feature units].
POSE_STEP = 1e-6
FEATURE_STEP = 1e-7


def goal_relative(T_wc: npt.ArrayLike, T_wc_star: npt.ArrayLike) -> np.ndarray:
    """``log6(T_wc*^-1 T_wc)`` of each pose: ``(n, 6)`` [m, rad] from ``(n, 4, 4)``."""
    inv = pin.SE3(np.asarray(T_wc_star, dtype=float)).inverse()
    return np.array([pin.log6(inv * pin.SE3(H)).vector for H in np.asarray(T_wc, dtype=float)])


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
    backend: object, goal: Goal, law: object, intrinsics: object, dt: float, T_wc: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """``G_k = dx_{k+1}/dx_k`` and ``B_k = -dx_{k+1}/ds*`` at each pose of a path.

    Central differences of one iteration of the real loop (:class:`ServoStep` then the
    backend's step) at the poses ``T_wc`` ``(n, 4, 4)`` of a noise-free backend (the
    free-flying camera: exact measurements), in goal-relative coordinates.

    Returns:
        ``(n, 6, 6)`` and ``(n, 6, k)``.
    """
    T_star = pin.SE3(np.asarray(goal.T_wc_star.homogeneous, dtype=float))  # type: ignore[union-attr]
    T_star_inv = T_star.inverse()
    k = len(goal.s_star)

    def iterate(x: np.ndarray, s_star: np.ndarray) -> np.ndarray:
        backend.reset(T_star * pin.exp6(x))  # type: ignore[attr-defined]
        rule = ServoStep(dataclasses.replace(goal, s_star=s_star), law, intrinsics, 0.0)  # type: ignore[arg-type]
        v_c = rule(backend.observe(noisy=False)).v_c  # type: ignore[attr-defined]
        backend.step(v_c, dt)  # type: ignore[attr-defined]
        return pin.log6(T_star_inv * backend.T_wc).vector  # type: ignore[attr-defined]

    G = np.zeros((len(T_wc), 6, 6))
    B = np.zeros((len(T_wc), 6, k))
    s_star = np.asarray(goal.s_star, dtype=float)
    for i, x in enumerate(goal_relative(T_wc, T_star.homogeneous)):
        for j in range(6):
            h = np.zeros(6)
            h[j] = POSE_STEP
            G[i, :, j] = (iterate(x + h, s_star) - iterate(x - h, s_star)) / (2 * POSE_STEP)
        for j in range(k):
            h = np.zeros(k)
            h[j] = FEATURE_STEP
            # an error e on s is the goal moved by -e
            B[i, :, j] = (iterate(x, s_star - h) - iterate(x, s_star + h)) / (2 * FEATURE_STEP)
    return G, B


@dataclass(frozen=True)
class PathComparison:
    """The arm's path against the free-flying camera's from one start.

    Attributes:
        arm, free: The two trajectories (the arm's measured, the free-flying camera's exact).
        floor: The arm's feature floor ``f`` at the goal.
        deviation: ``(n, 2)`` ``|x'_k - x_k|``, translation [m] and rotation [rad] parts of
            the goal-relative poses (``n``: the iterations both ran).
        bound: ``(n, 2)`` the first-order bound from ``f`` (:func:`propagated_bound`).
        bound_measured: ``(n, 2)`` the same bound from the measurement error as measured
            along the path, ``max(f, measurement_error[k])`` at iteration ``k``.
        measurement_error: ``(n,)`` the arm's error along its path (:func:`measurement_error`:
            its ``s`` and ``L`` against the exact ones at the same pose, and the twist it did
            not realise), the sum of ``error_parts`` ``(n, 3)``.
        error: ``(n,)`` ``|s - s*|`` of the free-flying path.
    """

    arm: Trajectory
    free: Trajectory
    floor: float
    deviation: np.ndarray
    bound: np.ndarray
    bound_measured: np.ndarray
    measurement_error: np.ndarray
    error_parts: np.ndarray
    error: np.ndarray

    def within(self, measured: bool = False) -> np.ndarray:
        """``(n,)`` whether both parts of the deviation are within :attr:`bound` (or
        :attr:`bound_measured`)."""
        bound = self.bound_measured if measured else self.bound
        return np.all(self.deviation <= bound, axis=1)

    def floor_reached(self, factor: float = 1.0) -> int:
        """The first iteration at which the free path's ``|s - s*|`` is below ``factor f``
        (``n`` if never)."""
        below = np.flatnonzero(self.error < factor * self.floor)
        return int(below[0]) if len(below) else len(self.error)


def compare_paths(path: str, overrides: list[str] = []) -> PathComparison:  # noqa: B006
    """Run a scenario on the arm (``robot.mode: kinematic``, no noise) and on the
    free-flying camera from the same start, and bound the arm's deviation by its floor.

    Args:
        path: A scenario file with the arm (``backend: mujoco``).
        overrides: ``--set`` overrides (``key=value``) for both runs.

    Raises:
        InputError: a scenario without the arm.
    """
    from legvs.runs import experiment
    from legvs.scenario import spec

    common = [*overrides, "noise.pixel_sigma=0", "noise.frame_sigma=0", "output.plots=false"]
    sc_arm = spec.load(path, [*common, "robot.mode=kinematic"])
    if sc_arm.backend != "mujoco":
        raise InputError(f"{path}: expected backend mujoco (the arm), got {sc_arm.backend!r}")
    arm = experiment.simulate(experiment.prepare(sc_arm, path))
    exp = experiment.prepare(spec.load(path, [*common, "backend=kinematic"]), path)
    free = experiment.simulate(exp)
    backend = exp.plan.build(exp.features.moment_order())
    try:
        goal = teach(backend, exp.features, exp.plan.goal)
        n = min(arm.iterations, free.iterations)
        G, B = sensitivities(backend, goal, exp.law, backend.intrinsics, exp.config.dt,
                             free.T_wc[:n])  # fmt: skip
        x_arm = goal_relative(arm.T_wc[:n], arm.T_wc_star)
        x_free = goal_relative(free.T_wc[:n], free.T_wc_star)
        d = x_arm - x_free
        floor = float(arm.feature_floor or 0.0)
        parts = measurement_error(arm, backend, goal, exp.law, exp.config.dt, n)
    finally:
        backend.close()
    return PathComparison(
        arm=arm,
        free=free,
        floor=floor,
        deviation=np.c_[np.linalg.norm(d[:, :3], axis=1), np.linalg.norm(d[:, 3:], axis=1)],
        bound=propagated_bound(G, B, floor, d[0]),
        bound_measured=propagated_bound(G, B, np.maximum(floor, parts.sum(axis=1)), d[0]),
        measurement_error=parts.sum(axis=1),
        error_parts=parts,
        error=np.linalg.norm(free.error[:n], axis=1),
    )


def measurement_error(
    arm: Trajectory, backend: object, goal: Goal, law: ServoLaw, dt: float, n: int
) -> np.ndarray:
    """``(n, 3)`` what the arm's law sees wrong at each of its first ``n`` iterations, as
    feature errors that would change the twist as much (``docs/derivations.md`` section 8):

    0. ``|e_s|``: the arm's measured ``s' - s*'`` minus the exact ``s - s*`` at the same
       goal-relative pose (each about its own goal: a constant bias of the rendering cancels);
    1. ``||(L^' - L^) L^+||_2 |s' - s*'|``: the error of the measured interaction matrix
       (``L^'``, ``L^``: the law's estimates from the measured and the exact ``L``,
       :func:`legvs.control.law.interaction_estimate`), which multiplies the remaining error;
    2. ``|L^ r| / lambda``: what the arm did not realise of the twist, ``r = log6(T_k^-1
       T_{k+1}) / dt - v_k`` (its joint velocities are held over ``dt``; 0 at the last
       iteration).

    Args:
        arm: The arm's trajectory.
        backend: The free-flying camera (exact measurements), moved by this function.
        goal: The free-flying camera's taught goal (exact ``s*``, ``L*``).
        law: The servo law both ran; dt: its period [s].
        n: How many iterations.
    """
    from legvs.control.law import interaction_estimate

    T_star = pin.SE3(np.asarray(goal.T_wc_star.homogeneous, dtype=float))  # type: ignore[union-attr]
    out = np.zeros((n, 3))
    for k, x in enumerate(goal_relative(arm.T_wc[:n], arm.T_wc_star)):
        backend.reset(T_star * pin.exp6(x))  # type: ignore[attr-defined]
        obs = backend.observe(noisy=False)  # type: ignore[attr-defined]
        fv = goal.features.evaluate(obs.moments, obs.plane)
        L_hat = interaction_estimate(fv.L, goal.L_star, law.interaction)
        L_arm = interaction_estimate(arm.L[k], arm.L_star, law.interaction)
        norm = float(np.linalg.norm(arm.error[k]))
        out[k, 0] = np.linalg.norm(arm.error[k] - fv.error(goal.s_star))
        out[k, 1] = np.linalg.norm((L_arm - L_hat) @ np.linalg.pinv(L_hat), 2) * norm
        if k + 1 < len(arm.T_wc):
            step = pin.SE3(arm.T_wc[k]).inverse() * pin.SE3(arm.T_wc[k + 1])
            r = pin.log6(step).vector / dt - arm.v_c[k]
            gain = law.gain if isinstance(law.gain, float | int) else law.gain(norm)
            out[k, 2] = np.linalg.norm(L_hat @ r) / gain
    return out
