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
  :attr:`legvs.sim.base.Backend.goal_tolerance` of the backend)

gives ``false_equilibrium``. A run stopped by the pose thresholds
(``control.translation_tol`` / ``rotation_tol``) is at the goal by construction and stays
``converged``.

Pose errors are measured to the nearest *equivalent* goal
(:func:`legvs.targets.poses.equivalent_goals`): a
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
import pinocchio as pin

from legvs.core.kernel import kernel

FALSE_EQUILIBRIUM = "false_equilibrium"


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


def goal_tolerance(
    default: tuple[float, float], translation: float | None = None, rotation: float | None = None
) -> tuple[float, float]:
    """``(translation [m], rotation [deg])``: the given values, else the backend's defaults
    (:attr:`legvs.sim.base.Backend.goal_tolerance`)."""
    dt, dr = default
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
