"""How a run's end is named: ``converged`` means the camera reached the goal *pose*.

Every simulator knows the true camera pose, so a run whose features reach ``s*``
(``|s - s*| < feature_tol``) while the camera is still away from the goal pose is not
called ``converged``: it stopped at a *false equilibrium* of the servo law (``L^+ e = 0``
with ``e = 0`` reached by another pose that gives the same features), and ends with the
status :data:`FALSE_EQUILIBRIUM` (exit status 1 in ``legvs run``).

The rule (:func:`classify`), applied once when a loop ends (single runs and the batched
free-flying loop alike):

- the loop stopped on the feature tolerance, and
- the final pose error to the goal is at or beyond the *goal tolerances* in translation
  [m] **or** rotation [deg]
  (``control.goal_translation_tol`` / ``control.goal_rotation_tol``; by default
  :data:`GOAL_TOLERANCES` of the backend)

gives ``false_equilibrium``. A run stopped by the pose thresholds
(``control.translation_tol`` / ``rotation_tol``) is at the goal by construction and stays
``converged``.

Pose errors are measured to the nearest *equivalent* goal (:func:`equivalent_goals`): a
target with a k-fold rotational symmetry about its normal through its centroid (the
square: k = 4) looks the same from the goal pose turned by ``2 pi j / k`` about that axis,
so those poses are goals too. :func:`goal_errors` is the one place that computes pose
errors to the goal (the recorded per-iteration errors, the pose stopping rule, the batched
loop).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.kernel import kernel

FALSE_EQUILIBRIUM = "false_equilibrium"

#: Default goal tolerances (translation [m], rotation [deg]) per backend. The free-flying
#: camera has exact geometry: at the goal, ``|s - s*| < 1e-6`` leaves pose errors of about
#: 1e-7 m (up to about 4e-5 m where ``L*`` is weakly conditioned), far below 1 mm. The
#: rendered arm measures segmented frames: about 0.5 mm / 0.05 deg at the goal.
GOAL_TOLERANCES: dict[str, tuple[float, float]] = {
    "kinematic": (1e-3, 0.1),
    "mujoco": (5e-3, 0.5),
}


@kernel
def goal_errors(H: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translation [m] and rotation [deg] errors of poses to the nearest equivalent goal.

    The rotation error to goal ``g`` is the angle of ``R_g^T R``,
    ``acos((tr(R_g^T R) - 1) / 2)``; the goal kept for each pose is the one with the
    smallest rotation error (the first on ties), and its translation error
    ``|t - t_g|`` is reported with it.

    Args:
        H: ``(n, 4, 4)`` homogeneous camera poses.
        goals: ``(G, 4, 4)`` equivalent goal poses, G >= 1 (:func:`equivalent_goals`).

    Returns:
        ``(n,)`` translation errors [m] and ``(n,)`` rotation errors [deg].
    """
    n = H.shape[0]
    et = np.empty(n)
    er = np.empty(n)
    for k in range(n):
        best_r = np.inf
        best_t = np.inf
        for g in range(goals.shape[0]):
            tr = 0.0
            for i in range(3):
                for j in range(3):
                    tr += goals[g, i, j] * H[k, i, j]
            c = min(1.0, max(-1.0, (tr - 1.0) / 2.0))
            r = math.degrees(math.acos(c))
            if r < best_r:
                d0 = H[k, 0, 3] - goals[g, 0, 3]
                d1 = H[k, 1, 3] - goals[g, 1, 3]
                d2 = H[k, 2, 3] - goals[g, 2, 3]
                best_r = r
                best_t = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        et[k] = best_t
        er[k] = best_r
    return et, er


def goal_error(T_wc: pin.SE3, goals: np.ndarray) -> tuple[float, float]:
    """:func:`goal_errors` of one pose: ``(translation [m], rotation [deg])``."""
    et, er = goal_errors(T_wc.homogeneous[None], goals)
    return float(et[0]), float(er[0])


def symmetry_order(points: npt.ArrayLike, max_order: int = 8, tol: float = 1e-9) -> int:
    """Largest ``k <= max_order`` such that turning the planar target by ``2 pi / k`` about
    its centroid maps it onto itself (1: no rotational symmetry).

    Args:
        points: ``(N, 2)`` target points or polygon vertices [m].
        tol: Match tolerance relative to the target's size.
    """
    p = np.asarray(points, dtype=float)
    c = p.mean(axis=0)
    q = p - c
    size = max(float(np.abs(q).max()), 1e-300)
    for k in range(max_order, 1, -1):
        a = 2.0 * math.pi / k
        R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        turned = q @ R.T
        d = np.linalg.norm(turned[:, None, :] - q[None, :, :], axis=-1)
        if np.all(d.min(axis=1) < tol * size) and np.all(d.min(axis=0) < tol * size):
            return k
    return 1


def equivalent_goals(
    T_wc_star: pin.SE3, points: npt.ArrayLike, T_wo: pin.SE3 | None = None
) -> np.ndarray:
    """Goal poses that see the same image as ``T_wc_star``: ``(k, 4, 4)``, the first one
    ``T_wc_star`` itself.

    With ``k = symmetry_order(points)`` and ``S_j`` the rotation by ``2 pi j / k`` about the
    target's normal through its centroid (of the points, which is the symmetry centre),
    expressed in the world, ``S_j T_wc_star`` sees ``S_j^-1 P = P``.

    Args:
        T_wc_star: The desired camera pose in the world.
        points: ``(N, 2)`` target points on the plane ``z_o = 0`` of the target frame [m].
        T_wo: Target frame in the world (default: the world frame).
    """
    p = np.asarray(points, dtype=float)
    k = symmetry_order(p)
    c = np.r_[p.mean(axis=0), 0.0]
    T_wo = pin.SE3.Identity() if T_wo is None else T_wo
    goals = []
    for j in range(k):
        a = 2.0 * math.pi * j / k
        turn = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, a), c - pin.rpy.rpyToMatrix(0.0, 0.0, a) @ c)
        goals.append((T_wo * turn * T_wo.inverse() * T_wc_star).homogeneous)
    return np.ascontiguousarray(goals)


def backend_goals(backend: object, T_wc_star: pin.SE3) -> np.ndarray:
    """:func:`equivalent_goals` for a simulator whose ``target`` is a
    :class:`~legvs.targets.Target` (world frame) or has ``target`` and ``T_wo`` (the arm's
    scene); a backend without one gets ``T_wc_star`` alone."""
    t = getattr(backend, "target", None)
    if t is None:
        return T_wc_star.homogeneous[None].copy()
    if hasattr(t, "T_wo"):
        return equivalent_goals(T_wc_star, t.target.points, t.T_wo)
    return equivalent_goals(T_wc_star, t.points)


def goal_tolerance(
    backend: str, translation: float | None = None, rotation: float | None = None
) -> tuple[float, float]:
    """``(translation [m], rotation [deg])``: the given values, else the backend's defaults."""
    dt, dr = GOAL_TOLERANCES.get(backend, GOAL_TOLERANCES["mujoco"])
    return (dt if translation is None else translation, dr if rotation is None else rotation)


def classify(
    status: str,
    message: str,
    feature_error: float | None,
    feature_tol: float,
    translation_error: float | None,
    rotation_error: float | None,
    tolerance: Sequence[float],
) -> tuple[str, str]:
    """The final ``(status, message)`` of a run (the rule of the module docstring).

    Args:
        status, message: What the loop reported.
        feature_error: Final ``|s - s*|``.
        feature_tol: The loop's feature tolerance.
        translation_error: Final distance to the nearest goal [m].
        rotation_error: Final rotation to it [deg].
        tolerance: Goal tolerances ``(translation [m], rotation [deg])``.
    """
    if status != "converged" or feature_error is None or not feature_error < feature_tol:
        return status, message
    if translation_error is None or rotation_error is None:
        return status, message
    tol_t, tol_r = float(tolerance[0]), float(tolerance[1])
    if translation_error < tol_t and rotation_error < tol_r:
        return status, message
    return FALSE_EQUILIBRIUM, (
        f"features reached s* ({message}: |s - s*| = {feature_error:.3g} < {feature_tol:g}), "
        f"but the camera is {1e3 * translation_error:.3g} mm and "
        f"{rotation_error:.3g} deg from the goal pose (goal tolerance "
        f"{1e3 * tol_t:g} mm, {tol_r:g} deg)"
    )
