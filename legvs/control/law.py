"""The servo law ``v_c = -lambda L^+ (s - s*)`` (Chaumette & Hutchinson 2006).

``L^`` is the interaction matrix at the current pose, at the desired pose, or their mean
(Malis 2004). The gain is constant or adaptive (Kermorgant & Chaumette 2014):
``lambda(|e|) = (l0 - linf) exp(-l0' |e| / (l0 - linf)) + linf``, large near the goal
(``l0``) and small far from it (``linf``), with slope ``-l0'`` at ``|e| = 0``.

The Levenberg-Marquardt inverse ``(H + mu diag(H))^-1 L^T``, ``H = L^T L``, is Collewet &
Marchand's law for photometric servoing ("Photometric visual servoing", IEEE T-RO 27(4),
2011). Its damping may follow a schedule over the iterations of a run, as the reference C++
library's example ``photometricVisualServoing`` runs it: ``mu = 0.01`` first, ``1e-4`` from
the 90th iteration on (``damping_schedule = ((90, 1e-4),)``): a large ``mu`` while the
linear model is poor, a Gauss-Newton step near the goal.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from legvs.control.rules import (
    INTERACTION_CODES,
    choose_interaction,
    gain_parameters,
    limits_of,
    saturation_scale,
    scheduled_gain,
)
from legvs.control.visibility import VisibilityGuard
from legvs.core.linalg import damped_solve, truncated_solve
from legvs.errors import expect

INTERACTIONS: tuple[str, ...] = ("current", "desired", "mean")
PSEUDO_INVERSES: tuple[str, ...] = ("damped", "truncated", "levenberg-marquardt")


@dataclass(frozen=True)
class AdaptiveGain:
    """``lambda(|e|) = (l0 - linf) exp(-l0_slope |e| / (l0 - linf)) + linf``.

    Attributes:
        l0: Gain at ``|e| = 0`` [1/s].
        linf: Gain as ``|e| -> inf`` [1/s].
        l0_slope: ``-d lambda / d|e|`` at 0.
    """

    l0: float
    linf: float
    l0_slope: float

    def __post_init__(self) -> None:
        expect(self.linf > 0, "control.gain.linf", "a positive gain", self.linf)
        expect(self.linf < self.l0, "control.gain.l0", f"a gain above linf = {self.linf}", self.l0)
        expect(self.l0_slope > 0, "control.gain.slope", "a positive slope", self.l0_slope)

    def __call__(self, norm_e: float) -> float:
        return scheduled_gain(gain_parameters(self), norm_e)


@dataclass(frozen=True)
class ServoLaw:
    """Configuration of the servo law.

    Attributes:
        gain: Constant gain [1/s] or an :class:`AdaptiveGain`.
        interaction: Which ``L^``: ``current``, ``desired`` or ``mean``.
        pseudo_inverse: ``damped`` (``(L^T L + mu^2 I)^-1 L^T``), ``truncated`` (SVD,
            singular values below ``rcond * s_max`` dropped) or ``levenberg-marquardt``
            (``(H + mu diag(H))^-1 L^T``, ``H = L^T L``: Collewet & Marchand 2011's law for
            photometric servoing).
        damping: ``mu`` of the damped or Levenberg-Marquardt inverse (0: plain least
            squares).
        damping_schedule: ``((k, mu), ...)``, ``k`` increasing from 1: from the ``k``-th
            iteration of a run on, the Levenberg-Marquardt damping is ``mu`` (before the
            first ``k``: ``damping``). Empty: ``damping`` throughout.
        rcond: Relative threshold of the truncated inverse.
        max_linear: Saturation of ``|v|`` [m/s] (None: none). The whole twist is scaled.
        max_angular: Saturation of ``|w|`` [rad/s] (None: none).
        visibility: A :class:`~legvs.control.visibility.VisibilityGuard` that shapes the error the
            loops pass to :func:`servo` (None: none; :func:`servo` itself does not use it).
    """

    gain: float | AdaptiveGain = 0.5
    interaction: str = "mean"
    pseudo_inverse: str = "damped"
    damping: float = 0.0
    rcond: float = 1e-6
    max_linear: float | None = None
    max_angular: float | None = None
    visibility: VisibilityGuard | None = None
    damping_schedule: tuple[tuple[int, float], ...] = ()

    @property
    def gain_at_goal(self) -> float:
        """``lambda(0)`` [1/s]: the gain that sets the decrease near the goal."""
        return self.gain.l0 if isinstance(self.gain, AdaptiveGain) else float(self.gain)

    def __post_init__(self) -> None:
        if not isinstance(self.gain, AdaptiveGain):
            expect(self.gain > 0, "control.gain", "a positive gain", self.gain)
        expect(
            self.interaction in INTERACTIONS,
            "control.interaction",
            f"one of {INTERACTIONS}",
            self.interaction,
        )
        expect(
            self.pseudo_inverse in PSEUDO_INVERSES,
            "control.pseudo_inverse",
            f"one of {PSEUDO_INVERSES}",
            self.pseudo_inverse,
        )
        expect(self.damping >= 0, "control.damping", "a damping >= 0", self.damping)
        steps = tuple((k, mu) for k, mu in self.damping_schedule)
        expect(
            all(isinstance(k, int) and k >= 1 and mu >= 0 for k, mu in steps)
            and all(a[0] < b[0] for a, b in itertools.pairwise(steps)),
            "control.damping_schedule",
            "[[iteration, damping], ...] with iterations increasing from 1 and dampings >= 0",
            [list(x) for x in steps],
        )
        object.__setattr__(self, "damping_schedule", steps)
        expect(
            not steps or self.pseudo_inverse == "levenberg-marquardt",
            "control.damping_schedule",
            "a schedule with control.pseudo_inverse: levenberg-marquardt only (or [])",
            [list(x) for x in steps],
        )
        for key in ("max_linear", "max_angular"):
            lim = getattr(self, key)
            expect(lim is None or lim > 0, f"control.{key}", "a positive limit or null", lim)

    def damping_at(self, iteration: int) -> float:
        """``mu`` at the ``iteration``-th iteration of a run (1-based; ``damping_schedule``)."""
        mu = self.damping
        for k, value in self.damping_schedule:
            if iteration < k:
                break
            mu = value
        return mu


@dataclass(frozen=True)
class ControlResult:
    """One evaluation of the servo law.

    Attributes:
        v_c: ``(6,)`` camera twist in the camera frame [m/s, rad/s].
        gain: Gain used [1/s].
        saturated: True when the twist was scaled down by a limit.
    """

    v_c: np.ndarray
    gain: float
    saturated: bool


def pseudo_inverse_solve(
    L: np.ndarray, e: np.ndarray, law: ServoLaw, damping: float | None = None
) -> np.ndarray:
    """``L^+ e`` by the configured pseudo-inverse, with ``damping`` (default
    ``law.damping``)."""
    mu = law.damping if damping is None else damping
    if law.pseudo_inverse == "truncated":
        return truncated_solve(L, e, law.rcond)
    if law.pseudo_inverse == "levenberg-marquardt":
        H = L.T @ L
        try:
            return np.linalg.solve(H + mu * np.diag(np.diag(H)), L.T @ e)
        except np.linalg.LinAlgError:
            return truncated_solve(L, e, law.rcond)
    return damped_solve(L, e, mu, law.rcond)


def interaction_estimate(L: np.ndarray, L_star: np.ndarray, which: str) -> np.ndarray:
    """``(k, 6)`` ``L^`` from the current and desired interaction matrices
    (:func:`legvs.control.rules.choose_interaction`)."""
    out = np.empty(np.shape(L_star))
    A, B = np.ascontiguousarray(L, dtype=float), np.ascontiguousarray(L_star, dtype=float)
    choose_interaction(A, B, INTERACTION_CODES[which], out)
    return out


def servo(
    error: npt.ArrayLike,
    L: np.ndarray,
    L_star: np.ndarray,
    law: ServoLaw,
    iteration: int | None = None,
) -> ControlResult:
    """``v_c = -lambda L^+ e`` with saturation (the rules of :mod:`legvs.control.rules`).

    Args:
        error: ``(k,)`` feature error ``s - s*`` (angles wrapped).
        L: ``(k, 6)`` interaction matrix at the current pose.
        L_star: ``(k, 6)`` interaction matrix at the desired pose.
        law: Servo-law configuration.
        iteration: The 1-based iteration of the run, for ``law.damping_schedule`` (the
            servo step passes its count); None: ``law.damping``, unscheduled.
    """
    e = np.asarray(error, dtype=float)
    lam = scheduled_gain(gain_parameters(law.gain), float(np.linalg.norm(e)))
    mu = law.damping if iteration is None else law.damping_at(iteration)
    L_hat = interaction_estimate(L, L_star, law.interaction)
    v = -lam * pseudo_inverse_solve(L_hat, e, law, mu)
    scale = 1.0
    if law.max_linear is not None or law.max_angular is not None:
        scale = saturation_scale(v, limits_of(law.max_linear, law.max_angular))
    return ControlResult(v * scale if scale < 1.0 else v, lam, scale < 1.0)
