"""The per-iteration rules of the servo, compiled once for every loop that servoes.

Each rule is a small compiled function (:func:`legvs.core.kernel.inline_kernel`) called by
the one servo step (:class:`legvs.loop.step.ServoStep`, through :func:`legvs.control.law.servo`)
and by the batched free-flying loop (:func:`legvs.loop.batched.run_batch`) alike, so the
two loops cannot drift apart:

* the gain schedule :func:`scheduled_gain`: ``lambda`` constant, or adaptive
  ``lambda(|e|) = (l0 - linf) exp(-l0' |e| / (l0 - linf)) + linf`` [1/s];
* the choice of ``L^`` :func:`choose_interaction`: current ``L``, desired ``L*`` or
  ``(L + L*) / 2``;
* the velocity limits :func:`saturation_scale`: the whole twist scaled so that
  ``|v| <= max_linear`` [m/s] and ``|w| <= max_angular`` [rad/s];
* the verdicts :func:`settle_count` and :func:`verdict`: converged (``|s - s*| <
  feature_tol`` held for ``settle`` iterations, or a pose test), diverged (``|s - s*|`` not
  finite or beyond ``divergence`` times its first value), stagnated (:func:`stagnation`);
* the stagnation rule :func:`stagnation`: the servo has reached the fixed point its
  measurement allows when, over the last ``n`` iterations (``n`` a few time constants
  ``1 / lambda``: :func:`stall_iterations`), the mean of ``log |s - s*|`` over the newer
  half of the window is no lower than over the older half by more than ``stall_change``
  (relative), and no higher by more than that or twice its standard error (an error that
  grows is not at a fixed point either). An error that still falls by more than
  ``stall_change`` from one half-window to the next never stops the run. It also gives
  the error's *jitter* over the window, ``sqrt(mean |e_t - 2 e_(t-1) + e_(t-2)|^2 / 6)``:
  the spread of white measurement noise about the fixed point (``6 sigma^2`` for noise
  of variance ``sigma^2``), blind to a smooth drift of ``e`` (:mod:`legvs.loop.status`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from legvs.core.kernel import inline_kernel, kernel

#: Codes of ``L^`` for :func:`choose_interaction`.
INTERACTION_CODES: dict[str, int] = {"current": 0, "desired": 1, "mean": 2}

#: Verdicts of :func:`verdict`.
RUNNING, CONVERGED, DIVERGED, STAGNATED = 0, 1, 2, 3

#: Fewest iterations of a stagnation window (a high gain's few time constants are too few
#: samples for a trend and its standard error).
MIN_STALL_ITERATIONS = 30

#: Standard errors within which a trend of ``log |s - s*|`` counts as none.
STALL_SIGNIFICANCE = 2.0


@inline_kernel
def scheduled_gain(gain: np.ndarray, norm_e: float) -> float:
    """The gain at ``|e| = norm_e`` [1/s].

    Args:
        gain: ``(4,)``: ``[0, lambda, 0, 0]`` (constant) or ``[1, l0, linf, l0']``
            (adaptive: :class:`legvs.control.law.AdaptiveGain`).
        norm_e: ``|s - s*|``.
    """
    if gain[0] > 0.5:
        d = gain[1] - gain[2]
        return d * math.exp(-gain[3] * norm_e / d) + gain[2]
    return gain[1]


@kernel(loop=True)
def choose_interaction(L: np.ndarray, L_star: np.ndarray, which: int, out: np.ndarray) -> None:
    """``L^`` into ``out`` (``(k, 6)``): ``L`` (0), ``L*`` (1) or ``(L + L*) / 2`` (2)."""
    for i in range(L.shape[0]):
        for j in range(6):
            if which == 0:
                out[i, j] = L[i, j]
            elif which == 1:
                out[i, j] = L_star[i, j]
            else:
                out[i, j] = 0.5 * (L[i, j] + L_star[i, j])


@inline_kernel
def saturation_scale(v: np.ndarray, limits: np.ndarray) -> float:
    """The factor (``<= 1``) that brings the twist ``v`` within ``limits``.

    Args:
        v: ``(6,)`` twist ``(v, w)`` [m/s, rad/s].
        limits: ``(2,)`` ``|v|`` [m/s] and ``|w|`` [rad/s] limits, ``<= 0`` for none.
    """
    scale = 1.0
    if limits[0] > 0:
        n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        scale = min(scale, limits[0] / max(n, 1e-300))
    if limits[1] > 0:
        n = math.sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5])
        scale = min(scale, limits[1] / max(n, 1e-300))
    return scale


@inline_kernel
def settle_count(below: int, norm_e: float, feature_tol: float) -> int:
    """Consecutive iterations with ``|s - s*| < feature_tol``, this one included."""
    return below + 1 if norm_e < feature_tol else 0


@inline_kernel
def verdict(
    norm_e: float,
    first_norm: float,
    below: int,
    settle: int,
    at_goal: bool,
    divergence: float,
    stagnant: bool,
) -> int:
    """:data:`CONVERGED`, :data:`DIVERGED`, :data:`STAGNATED` or :data:`RUNNING`, in that
    order of precedence.

    Args:
        norm_e: ``|s - s*|`` now; first_norm: at the first iteration.
        below: :func:`settle_count`; settle: iterations below ``feature_tol`` to converge.
        at_goal: A pose test said the camera is at the goal.
        divergence: Diverged beyond this multiple of ``first_norm``.
        stagnant: :func:`stagnation` found the error no longer changing.
    """
    if below >= settle or at_goal:
        return CONVERGED
    if not math.isfinite(norm_e) or norm_e > divergence * max(first_norm, 1e-12):
        return DIVERGED
    if stagnant:
        return STAGNATED
    return RUNNING


@kernel
def stagnation(
    history: np.ndarray, it: int, norm_e: float, bend2: float, change: float
) -> tuple[bool, float]:
    """Record iteration ``it`` and test the window of the last ``n`` for stagnation.

    The window's older and newer halves (``h = n // 2`` iterations each) are compared by
    their means of ``y = log |e|``, ``d = mean_new - mean_old``: the error has stagnated
    when it no longer decreases, ``d > -change``, nor grows beyond its own scatter,
    ``d < max(change, 2 se(d))`` (``se(d)`` from the halves' variances). An error that
    falls by more than ``change`` (relative) from one half to the next never stops the
    run. Tested from iteration ``n + 1`` on (the window then excludes the first two
    iterations, which have no second difference).

    Args:
        history: ``(2, n)`` ring buffer (``log |e|`` and ``bend2``), written here; ``n = 0``:
            never stagnant.
        it: Iteration index (0 first).
        norm_e: ``|e_t|``; bend2: ``|e_t - 2 e_(t-1) + e_(t-2)|^2`` (0 at the first two
            iterations).
        change: Relative change of ``|e|`` between the halves below which it has stagnated.

    Returns:
        ``(stagnant, jitter)``: jitter ``sqrt(mean bend2 / 6)`` over the window (0 before
        the window is full).
    """
    n = history.shape[1]
    if n == 0:
        return False, 0.0
    slot = it % n
    history[0, slot] = math.log(max(norm_e, 1e-300))
    history[1, slot] = bend2
    if it <= n:
        return False, 0.0
    mean_b = 0.0
    for j in range(n):
        mean_b += history[1, j]
    jitter = math.sqrt(mean_b / n / 6.0)
    h = n // 2
    old = 0.0
    new = 0.0
    for t in range(h):  # t = 0: the oldest sample, at slot + 1
        old += history[0, (slot + 1 + t) % n]
        new += history[0, (slot + 1 + n - h + t) % n]
    old /= h
    new /= h
    var_old = 0.0
    var_new = 0.0
    for t in range(h):
        a = history[0, (slot + 1 + t) % n] - old
        b = history[0, (slot + 1 + n - h + t) % n] - new
        var_old += a * a
        var_new += b * b
    se = math.sqrt((var_old + var_new) / max(h - 1, 1) / h)
    d = new - old
    if not math.isfinite(d):
        return False, jitter
    return -change < d < max(change, STALL_SIGNIFICANCE * se), jitter


@functools.lru_cache(maxsize=256)
def gain_parameters(gain: object) -> np.ndarray:
    """``(4,)`` parameters of :func:`scheduled_gain` for a constant gain [1/s] or an
    adaptive one (a hashable object with ``l0``, ``linf`` and ``l0_slope``), read-only
    (one array per gain: a servo step asks for it at every iteration)."""
    if isinstance(gain, (int, float)):
        p = np.array([0.0, float(gain), 0.0, 0.0])
    else:
        p = np.array([1.0, gain.l0, gain.linf, gain.l0_slope])  # type: ignore[attr-defined]
    p.flags.writeable = False
    return p


def slowest_gain(gain: np.ndarray) -> float:
    """The smallest gain of :func:`scheduled_gain`'s parameters [1/s]: ``linf`` or ``lambda``."""
    return float(gain[2] if gain[0] > 0.5 else gain[1])


@functools.lru_cache(maxsize=256)
def limits_of(max_linear: float | None, max_angular: float | None) -> np.ndarray:
    """``(2,)`` limits of :func:`saturation_scale` (0 for none), read-only."""
    p = np.array([max_linear or 0.0, max_angular or 0.0])
    p.flags.writeable = False
    return p


def stall_iterations(smallest_gain: float, dt: float, window: float | None) -> int:
    """Iterations of the stagnation window: ``window`` time constants of the slowest gain,
    ``window / (lambda dt)``, at least :data:`MIN_STALL_ITERATIONS` (0: the rule is off).

    Args:
        smallest_gain: The smallest gain the law uses [1/s] (``linf`` of an adaptive gain).
        dt: Control period [s].
        window: Time constants ``1 / lambda`` (None: off).
    """
    if window is None:
        return 0
    return max(MIN_STALL_ITERATIONS, math.ceil(window / (smallest_gain * dt)))
