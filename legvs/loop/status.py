"""How a run's end is named: ``converged`` means the camera reached the goal *pose*.

A servo run stops at a fixed point: its features reached ``s*`` (``|s - s*| <
control.feature_tol``, held ``control.settle_time``), a pose test said the camera is at
the goal (``control.translation_tol`` / ``rotation_tol``), or the error stopped changing
(*stagnated*: :func:`legvs.control.rules.stagnation`, the fixed point its measurement
allows). Where the true camera pose is known (both simulators) the final pose, measured to
the nearest equivalent goal, names that fixed point (:func:`classify`, applied once when a
loop ends: single runs and the batched free-flying loop alike):

- within the *goal tolerance* (``control.goal_translation_tol`` [m] **and**
  ``goal_rotation_tol`` [deg], 1 mm and 0.1 deg by default, every backend and command):
  ``converged`` (also when the iteration budget ends there);
- else, the features at ``s*`` as well as the measurement tells (``|s - s*|`` below the
  *match tolerance* :func:`match_tolerance`: ``feature_tol``, or ``control.floor_factor``
  times the larger of the measured feature floor and the error's own jitter at the stop):
  ``near_goal`` within the *near-goal tolerance* (``control.near_goal_tol``, 5 mm
  and 0.5 deg: the measurement allows no closer) and
  :data:`FALSE_EQUILIBRIUM` beyond it (``L^+ e = 0`` at another pose that gives the same
  features);
- else ``stalled``: the error stopped decreasing with ``|s - s*|`` above what the
  measurement explains (a local minimum of the law);
- a run whose budget ends away from the goal stays ``max_iterations``.

Where the pose is unknown (a real camera, :class:`legvs.real.servo.Servo`), a stagnated
run is ``converged`` when ``|s - s*|`` is below the match tolerance or the law still acts
on the error as on measurement noise (:func:`law_reach` at least :data:`REACH`: a stop
with ``e`` outside the range of ``L^``, ``L^+ e = 0`` with ``e != 0``, is a local minimum),
else ``stalled``.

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
NEAR_GOAL = "near_goal"
STALLED = "stalled"
#: The goal tolerance ``(translation [m], rotation [deg])`` of every backend and command.
GOAL_TOLERANCE: tuple[float, float] = (1e-3, 0.1)
#: Within this ``(translation [m], rotation [deg])`` a fixed point away from the goal is
#: ``near_goal``, beyond it a false equilibrium.
NEAR_GOAL_TOLERANCE: tuple[float, float] = (5e-3, 0.5)


@kernel
def goal_errors(H: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translation [m] and rotation [deg] errors of poses to the nearest equivalent goal.

    The rotation error to goal ``g`` is the angle of ``R_g^T R``,
    ``acos((tr(R_g^T R) - 1) / 2)``; the goal kept for each pose is the one with the
    smallest rotation error (the first on ties), and its translation error
    ``|t - t_g|`` is reported with it.

    Args:
        H: ``(n, 4, 4)`` homogeneous camera poses.
        goals: ``(G, 4, 4)`` equivalent goal poses, G >= 1
            (:func:`~legvs.targets.poses.equivalent_goals`).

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
    translation: float | None = None, rotation: float | None = None
) -> tuple[float, float]:
    """``(translation [m], rotation [deg])``: the given values, else :data:`GOAL_TOLERANCE`."""
    dt, dr = GOAL_TOLERANCE
    return (dt if translation is None else translation, dr if rotation is None else rotation)


def match_tolerance(
    feature_tol: float, floor_factor: float, floor: float | None, jitter: float
) -> float:
    """``|s - s*|`` below which the features are at ``s*`` as well as the measurement tells:
    ``max(feature_tol, floor_factor x max(floor, jitter))``.

    Args:
        feature_tol: The loop's feature tolerance.
        floor_factor: ``control.floor_factor`` (0: ``feature_tol`` alone).
        floor: The feature floor measured at the goal (:func:`legvs.loop.runner.feature_floor`;
            None: not measured).
        jitter: The error's jitter over the stagnation window
            (:func:`legvs.control.rules.stagnation`).
    """
    return max(feature_tol, floor_factor * max(floor or 0.0, jitter))


#: :func:`law_reach` at or above which a stop on a real camera is at ``s*`` (noise).
REACH = 0.5


def law_reach(L_hat: np.ndarray, e: np.ndarray) -> float:
    """How much of ``e`` the law acts on, against measurement noise:
    ``|P e| / (|e| sqrt(min(1, 6 / k)))``, ``P = L^ L^+`` the projector on the range of
    ``L^`` (``(k, 6)``). About 1 for isotropic noise (or any error of 6 features with a
    full-rank ``L^``), near 0 for an error the law cannot reduce (a local minimum)."""
    e = np.asarray(e, dtype=float)
    norm = float(np.linalg.norm(e))
    if norm == 0.0:
        return 1.0
    x = np.linalg.lstsq(L_hat, e, rcond=None)[0]
    k = e.shape[0]
    return float(np.linalg.norm(L_hat @ x)) / (norm * math.sqrt(min(1.0, 6.0 / k)))


def classify(
    status: str,
    message: str,
    feature_error: float | None,
    match_tol: float,
    translation_error: float | None,
    rotation_error: float | None,
    tolerance: Sequence[float],
    near: Sequence[float] = NEAR_GOAL_TOLERANCE,
    reach: float | None = None,
) -> tuple[str, str]:
    """The final ``(status, message)`` of a run (the rule of the module docstring).

    Args:
        status, message: What the loop reported (``converged``, ``stagnated``,
            ``max_iterations`` are named here; any other status is final).
        feature_error: Final ``|s - s*|``.
        match_tol: :func:`match_tolerance`.
        translation_error: Final distance to the nearest goal [m] (None: unknown).
        rotation_error: Final rotation to it [deg].
        tolerance: Goal tolerances ``(translation [m], rotation [deg])``.
        near: Near-goal tolerances ``(translation [m], rotation [deg])``.
        reach: :func:`law_reach` at the stop, where the pose is unknown (None: not used).
    """
    if status not in ("converged", "stagnated", "max_iterations") or feature_error is None:
        return ("stalled" if status == "stagnated" else status), message
    at_s_star = feature_error < match_tol
    if translation_error is None or rotation_error is None:  # a real camera: features only
        if status != "stagnated":
            return status, message
        if at_s_star:
            return "converged", f"{message}: at s* within the match tolerance {match_tol:.3g}"
        if reach is not None and reach >= REACH:
            return "converged", f"{message}: at s* as far as the law acts (reach {reach:.2f})"
        extra = "" if reach is None else f", and the law acts on {reach:.2f} of it"
        return STALLED, f"{message}, above the match tolerance {match_tol:.3g}{extra}"
    tol_t, tol_r = float(tolerance[0]), float(tolerance[1])
    where = f"{1e3 * translation_error:.3g} mm and {rotation_error:.3g} deg from the goal pose"
    goal = f"goal tolerance {1e3 * tol_t:g} mm, {tol_r:g} deg"
    if translation_error < tol_t and rotation_error < tol_r:
        if status == "max_iterations":
            return "converged", f"{message}, {where} (within the {goal})"
        return "converged", message
    if status == "max_iterations":
        return status, message
    if not at_s_star:
        return STALLED, (f"{message}, above the match tolerance {match_tol:.3g}, {where} ({goal})")
    if translation_error < float(near[0]) and rotation_error < float(near[1]):
        return NEAR_GOAL, (
            f"{message}; at s* (|s - s*| = {feature_error:.3g} < {match_tol:.3g}) {where}: "
            f"beyond the {goal}, within the near-goal tolerance {1e3 * float(near[0]):g} mm, "
            f"{float(near[1]):g} deg"
        )
    return FALSE_EQUILIBRIUM, (
        f"features reached s* ({message}: |s - s*| = {feature_error:.3g} < {match_tol:.3g}), "
        f"but the camera is {where} ({goal})"
    )
