"""One servo iteration, written once: the goal, the features, the law and the stopping rules.

Every loop that servoes uses :class:`ServoStep`: the simulated loop
(:func:`legvs.loop.runner.run_loop`) and the real camera's :meth:`legvs.real.servo.Servo.step`
alike, so what is simulated is what runs on a camera; the batched free-flying loop
(:func:`legvs.loop.batched.run_batch`) calls the same compiled rules
(:mod:`legvs.control.rules`). An iteration, from what the camera sees (an
:class:`~legvs.sim.observation.Observation`: image points, plane, moments):

1. the bound features and their interaction matrix at the observed plane,
   ``s, L_s = features(m, (A, B, C))``;
2. the error ``e = s - s*`` (angles wrapped), and what the law sees of it: ``e`` itself, or
   the visibility guard's shaped error (:class:`legvs.control.visibility.VisibilityGuard`);
3. the twist ``v_c = -lambda L^+ e`` (:func:`legvs.control.law.servo`) [m/s, rad/s];
4. the verdict (:func:`legvs.control.rules.verdict`): ``converged`` once ``|e| <
   feature_tol`` has held for ``settle`` consecutive iterations (or a caller's pose test
   says the camera is at the goal), ``diverged`` when ``|e|`` is not finite or exceeds
   ``divergence`` times its first value, ``stagnated`` when the error no longer changes
   over the stagnation window (:func:`legvs.control.rules.stagnation`: the fixed point the
   measurement allows; :mod:`legvs.loop.status` names it), else None.

A target that is not found (:class:`~legvs.errors.TargetLost`) or features undefined where
the camera is (:class:`~legvs.errors.DegenerateError`) end the run with the status of
:func:`stop_status`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.control import rules
from legvs.control.law import ServoLaw, servo
from legvs.control.visibility import FeatureIndex
from legvs.errors import DegenerateError, InputError, TargetLost
from legvs.features.base import FeatureSet, FeatureValue
from legvs.sim.observation import Observation


@dataclass(frozen=True)
class Goal:
    """The goal of a servo, as taught: the bound features, ``s*``, ``L*`` and what was seen.

    Attributes:
        features: The feature set bound at the desired image (``a*``, ``Z*``, options).
        s_star: ``(k,)`` desired features; L_star: ``(k, 6)`` their interaction matrix.
        xy_star: ``(N, 2)`` normalized image points (or region centroid) at the goal.
        plane_star: ``(3,)`` plane ``(A, B, C)`` of the target at the goal [1/m].
        T_wc_star: The desired camera pose in the world, where it is known (simulators);
            None for a goal taught from an image of a real camera.
        taught: ``"pose"`` (seen from the desired pose) or ``"image"`` (a goal image).
    """

    features: FeatureSet
    s_star: np.ndarray
    L_star: np.ndarray
    xy_star: np.ndarray
    plane_star: np.ndarray
    T_wc_star: pin.SE3 | None = None
    taught: str = "pose"


def bind_goal(
    features: FeatureSet,
    observation: Observation,
    T_wc_star: pin.SE3 | None = None,
    taught: str = "pose",
) -> Goal:
    """Bind ``features`` to what the camera sees at the goal.

    ``Z*`` is ``1 / C*`` of the observed plane (the goal is taken parallel to the target).

    Raises:
        DegenerateError: a feature undefined at the goal.
    """
    z_star = 1.0 / float(observation.plane[2])
    bound = features.bind(observation.moments, z_star)
    fv = bound.evaluate(observation.moments, observation.plane)
    plane = np.asarray(observation.plane, dtype=float)
    return Goal(bound, fv.s, fv.L, observation.xy, plane, T_wc_star, taught)


@dataclass(frozen=True)
class Step:
    """What one iteration gives.

    Attributes:
        value: The features ``s`` and ``L_s`` at this frame.
        error: ``(k,)`` ``s - s*`` (what the record and the stopping rules use).
        v_c: ``(6,)`` camera twist in the camera frame [m/s, rad/s].
        norm: ``|s - s*|``.
        verdict: ``"converged"``, ``"diverged"``, ``"stagnated"`` or None (go on).
        message: Why the verdict (empty when None).
        jitter: The error's jitter over the stagnation window
            (:func:`legvs.control.rules.stagnation`; 0 before the window is full).
    """

    value: FeatureValue
    error: np.ndarray
    v_c: np.ndarray
    norm: float
    verdict: str | None
    message: str
    jitter: float = 0.0


def stop_status(exc: Exception) -> tuple[str, str]:
    """The status and message a loop ends with when a frame cannot be servoed:
    ``target_lost`` (the target is not found whole) or ``diverged`` (features undefined)."""
    if isinstance(exc, TargetLost):
        return "target_lost", str(exc)
    if isinstance(exc, DegenerateError):
        return "diverged", str(exc)
    raise TypeError(f"not a stopping error: {type(exc).__name__}")


#: Errors that end a loop at a frame (:func:`stop_status`), not a failure of legvs.
STOPPING_ERRORS: tuple[type[Exception], ...] = (TargetLost, DegenerateError)


#: Names of :func:`legvs.control.rules.verdict` (None: go on).
VERDICTS: dict[int, str | None] = {
    rules.RUNNING: None,
    rules.CONVERGED: "converged",
    rules.DIVERGED: "diverged",
    rules.STAGNATED: "stagnated",
}


class ServoStep:
    """The per-iteration rules of one servo run (one instance per run: it counts).

    Args:
        goal: The taught goal.
        law: The servo law (gain, ``L^``, pseudo-inverse, limits, visibility guard).
        intrinsics: The camera (the visibility guard's frame).
        feature_tol: ``|s - s*|`` below which the features are at the goal.
        settle: Consecutive iterations below ``feature_tol`` before ``converged`` (>= 1).
        divergence: ``diverged`` beyond this multiple of the first ``|s - s*|``.
        stall_window: Iterations of the stagnation window (0: no stagnation rule;
            :func:`legvs.control.rules.stall_iterations`).
        stall_change: Relative change of ``|s - s*|`` over the window below which it has
            stagnated.
    """

    def __init__(
        self,
        goal: Goal,
        law: ServoLaw,
        intrinsics: Intrinsics,
        feature_tol: float,
        settle: int = 1,
        divergence: float = 100.0,
        stall_window: int = 0,
        stall_change: float = 0.01,
    ) -> None:
        self.goal, self.law, self.intrinsics = goal, law, intrinsics
        self.feature_tol, self.settle, self.divergence = feature_tol, max(1, settle), divergence
        self.stall_change = stall_change
        features = goal.features
        self._index = (
            None if law.visibility is None else FeatureIndex.of(features.names(), features.angles())
        )
        self.iterations = 0
        self.first_norm: float | None = None
        self._below = 0  # consecutive iterations with |e| < feature_tol
        self._history = np.zeros((2, max(0, stall_window)))  # rules.stagnation's window
        self._last_e: list[np.ndarray] = []  # the two errors before this one

    @property
    def stall_window(self) -> int:
        """Iterations of the stagnation window (0: no stagnation rule)."""
        return int(self._history.shape[1])

    def __call__(self, observation: Observation, at_goal: Callable[[], bool] | None = None) -> Step:
        """One iteration on what the camera sees now.

        Args:
            observation: Image points, plane ``(A, B, C)`` [1/m] and moments.
            at_goal: Optional test of the camera's true pose (simulators): called only when
                the feature rule has not converged; True ends the run ``converged``.

        Raises:
            TargetLost, DegenerateError: features undefined at this frame (:func:`stop_status`).
        """
        g = self.goal
        fv = g.features.evaluate(observation.moments, observation.plane)
        e = fv.error(g.s_star)
        e_law = e  # what the law sees; the record and the stopping rules use e
        if self.law.visibility is not None:
            e_law = self.law.visibility.error(
                fv.s, g.s_star, e, observation.xy, self._index, self.intrinsics
            )
        v_c = servo(e_law, fv.L, g.L_star, self.law, self.iterations + 1).v_c
        norm = math.sqrt(float(e @ e))
        self.first_norm = norm if self.first_norm is None else self.first_norm
        self._below = rules.settle_count(self._below, norm, self.feature_tol)
        bend = 0.0
        if len(self._last_e) == 2:  # the second difference e_t - 2 e_(t-1) + e_(t-2)
            d = e - 2.0 * self._last_e[1] + self._last_e[0]
            bend = float(d @ d)
        self._last_e = [*self._last_e[-1:], e]
        stagnant, jitter = rules.stagnation(
            self._history, self.iterations, norm, bend, self.stall_change
        )
        self.iterations += 1
        pose = self._below < self.settle and at_goal is not None and at_goal()
        code = rules.verdict(
            norm, self.first_norm, self._below, self.settle, pose, self.divergence, stagnant
        )
        verdict, message = VERDICTS[code], ""
        if verdict == "converged":
            message = f"converged after {self.iterations} iterations"
        elif verdict == "diverged":
            message = f"feature error grew to {norm:.3g}"
        elif verdict == "stagnated":
            message = stagnated_message(self.iterations, norm, self._history.shape[1])
        return Step(fv, e, v_c, norm, verdict, message, float(jitter))


def stagnated_message(iterations: int, norm: float, window: int) -> str:
    """Why a run stopped on :func:`legvs.control.rules.stagnation` (before its status)."""
    return (
        f"|s - s*| = {norm:.3g} stopped decreasing (over the last {window} of "
        f"{iterations} iterations)"
    )


def as_pose(T: pin.SE3 | npt.ArrayLike | None) -> np.ndarray:
    """``(4, 4)`` homogeneous pose of ``T`` (NaN when unknown).

    Raises:
        InputError: not an SE3 or a finite-or-NaN ``(4, 4)`` array.
    """
    if T is None:
        return np.full((4, 4), np.nan)
    if isinstance(T, pin.SE3):
        return T.homogeneous
    try:
        H = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"T_wc: expected a pin.SE3 or a (4, 4) array, got {type(T).__name__}"
        ) from None
    if H.shape != (4, 4):
        raise InputError(f"T_wc: expected a pin.SE3 or a (4, 4) array, got shape {H.shape}")
    return H
