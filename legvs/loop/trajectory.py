"""The record of a run (:class:`Trajectory`): one row per iteration, and its statuses
(named by :func:`legvs.loop.status.classify`; docs/statuses.md).

``stopped`` is a real camera's record (:class:`legvs.real.servo.Servo`) whose caller stopped
giving frames while the servo was still running (e.g. the end of a replayed video).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

STATUSES: tuple[str, ...] = (
    "converged",
    "near_goal",
    "false_equilibrium",
    "stalled",
    "max_iterations",
    "target_lost",
    "diverged",
    "unreachable",
    "interrupted",
    "stopped",
    "failed",
)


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
        L: ``(n, k, 6)`` interaction matrices at the current pose (``(0, k, 6)`` for a set of
            more than :data:`legvs.loop.runner.RECORD_L_MAX` features).
        feature_floor: The measured feature floor at the goal, when measured
            (:func:`legvs.loop.runner.feature_floor`); feature_tol: the feature tolerance;
            settle_iterations: how many consecutive iterations below it make ``converged``.
        match_tol: ``|s - s*|`` below which the features counted as at ``s*`` when the run
            stopped (:func:`legvs.loop.status.match_tolerance`); feature_jitter: the error's
            jitter over the last stagnation window; stall_iterations: that window's length
            (0: no stagnation rule).
        goal_tolerance, near_goal_tolerance: ``(translation [m], rotation [deg])`` of
            :func:`legvs.loop.status.classify` (None where unknown).
        T_wc_star: ``(4, 4)`` the desired camera pose in the same world as ``T_wc`` (NaN
            where unknown: a real camera's goal taught from an image).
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
    feature_floor: float | None = None
    feature_tol: float | None = None
    settle_iterations: int | None = None
    match_tol: float | None = None
    feature_jitter: float | None = None
    stall_iterations: int | None = None
    goal_tolerance: tuple[float, float] | None = None
    near_goal_tolerance: tuple[float, float] | None = None
    T_wc_star: np.ndarray = field(default_factory=lambda: np.full((4, 4), np.nan))

    @property
    def iterations(self) -> int:
        return len(self.t)

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def goal_iteration(self) -> int | None:
        """The iteration from which the camera stayed within the goal tolerance to the end.

        The index ``i`` of the first record of the final run of records within the goal
        tolerance (``translation_error < goal_tolerance[0]`` and ``rotation_error <
        goal_tolerance[1]``, the test of :func:`legvs.loop.status.classify`): the
        iterations the servo took to reach the goal *for good* (a run that passes through
        the tolerance and leaves it again is not there yet); ``t[i]`` is that time [s].
        None where the last pose is outside the tolerance, or the pose or the tolerance
        is unknown (a real camera).
        """
        if self.goal_tolerance is None or not len(self.t):
            return None
        tol_t, tol_r = self.goal_tolerance
        inside = (self.translation_error < tol_t) & (self.rotation_error < tol_r)
        if not inside[-1]:
            return None
        outside = np.flatnonzero(~inside)
        return int(outside[-1]) + 1 if len(outside) else 0

    def summary(self) -> dict[str, object]:
        """Scalar results, JSON-ready: a value that is unknown (no iteration, or a pose a
        real camera's record does not know) is None, never NaN."""

        def last(a: np.ndarray) -> float | None:
            return float(a[-1]) if len(a) and np.isfinite(a[-1]) else None

        cond = self.condition[np.isfinite(self.condition)]
        settled = self.goal_iteration()
        goal = self.goal_tolerance or (None, None)
        near = self.near_goal_tolerance or (None, None)
        return {
            "status": self.status,
            "converged": self.converged,
            "message": self.message,
            "iterations": self.iterations,
            "sim_time_s": float(self.t[-1]) if len(self.t) else 0.0,
            "wall_time_s": self.wall_time_s,
            "final_feature_error": last(np.linalg.norm(self.error, axis=1)),
            "feature_floor": self.feature_floor,
            "feature_tol": self.feature_tol,
            "settle_iterations": self.settle_iterations,
            "match_tol": self.match_tol,
            "feature_jitter": self.feature_jitter,
            "stall_iterations": self.stall_iterations,
            "goal_translation_tol": goal[0],
            "goal_rotation_tol": goal[1],
            "near_goal_translation_tol": near[0],
            "near_goal_rotation_tol": near[1],
            "goal_iteration": settled,
            "goal_time_s": None if settled is None else float(self.t[settled]),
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
