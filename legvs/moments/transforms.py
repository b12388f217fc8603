"""Moment tables about another point, rotated or scaled: exact on tables of jets.

Each transform acts on a table ``M[p, q, :]`` whose last axis is a jet (:mod:`legvs.core.jet`:
value, then derivatives along the twist), so it maps a moment table and its interaction
matrix together; a table with a last axis of length 1 is a plain table of values. The
parameters (centre, angle, scales) are jets too: their own derivatives enter by the
product rule, so a centre that moves with the image (the centroid) is handled exactly.

Tables have order ``n = M.shape[0] - 1`` and hold ``m_pq`` for ``p + q <= n`` (zeros
elsewhere); every transform keeps the total order ``p + q``. Each takes an optional
:func:`~legvs.core.jet.workspace` ``ws`` that its result and scratch tables come from.
"""

from __future__ import annotations

import math

import numpy as np

from legvs.core.jet import Workspace, new_pair, new_table
from legvs.core.kernel import inline_kernel, kernel


@inline_kernel
def binomial_powers(a: float, b: float, T: np.ndarray) -> None:
    """Fill ``T[p, i] = C(p, i) a^i b^(p - i)`` (``(n + 1, n + 1)``): the coefficients of
    ``(a x + b)^p`` in ``x^i``. Written in place: each transform takes its two tables from
    one allocation."""
    n1 = T.shape[0]
    T[:, :] = 0.0
    T[0, 0] = 1.0
    for p in range(1, n1):
        for i in range(p + 1):
            T[p, i] = b * T[p - 1, i] + (a * T[p - 1, i - 1] if i > 0 else 0.0)


@inline_kernel
def about(m: np.ndarray, cx: np.ndarray, cy: np.ndarray, ws: Workspace | None = None) -> np.ndarray:
    """Moments about ``(cx, cy)``: ``mu_pq = sum (x - cx)^p (y - cy)^q``.

    Value: ``mu_pq = sum_ij C(p, i) C(q, j) (-cx)^(p-i) (-cy)^(q-j) m_ij`` (binomial
    expansion). Derivative: the same map on ``dm``, plus ``d mu_pq / d cx = -p mu_{p-1,q}``
    and ``d mu_pq / d cy = -q mu_{p,q-1}`` times the centre's own derivative.

    Args:
        m: ``(n + 1, n + 1, k)`` table of jets.
        cx, cy: ``(k,)`` jets of the centre.
        ws: Optional :func:`~legvs.core.jet.workspace` the result and scratch come from.
    """
    return _about(m, cx, cy, new_pair(ws, m.shape[0]), new_table(ws, m))


@kernel
def _about(
    m: np.ndarray, cx: np.ndarray, cy: np.ndarray, S: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """:func:`about` into the zero table ``out``, with ``S`` ``(2, n1, n1)`` as scratch.

    The transforms' loops take their tables as plain arrays (not the workspace): a
    compiled call costs a reference count per array passed.
    """
    n1 = m.shape[0]
    K = m.shape[2]
    Sx, Sy = S[0], S[1]
    binomial_powers(1.0, -cx[0], Sx)
    binomial_powers(1.0, -cy[0], Sy)
    for p in range(n1):
        for q in range(n1 - p):
            for i in range(p + 1):
                for j in range(q + 1):
                    w = Sx[p, i] * Sy[q, j]
                    for k in range(K):
                        out[p, q, k] += w * m[i, j, k]
    for p in range(n1):
        for q in range(n1 - p):
            for k in range(1, K):
                if p > 0:
                    out[p, q, k] -= p * out[p - 1, q, 0] * cx[k]
                if q > 0:
                    out[p, q, k] -= q * out[p, q - 1, 0] * cy[k]
    return out


@inline_kernel
def rotated(m: np.ndarray, theta: np.ndarray, ws: Workspace | None = None) -> np.ndarray:
    """Moments of the coordinates rotated by ``-theta``: ``z' = z e^(-i theta)``.

    With ``x' = c x + s y``, ``y' = -s x + c y`` (``c, s = cos theta, sin theta``),
    ``x'^p y'^q = sum_ab C(p, a) C(q, b) c^a s^(p-a) (-s)^b c^(q-b) x^(a+b) y^(p+q-a-b)``.
    ``theta`` is typically the target's own orientation, so the result is invariant to
    rotations about the optical axis. Derivative: the fixed-angle map on ``dm``, plus
    ``d mu'_pq / d theta = p mu'_{p-1,q+1} - q mu'_{p+1,q-1}`` (from ``dx'/dtheta = y'``,
    ``dy'/dtheta = -x'``). ``ws``: as for :func:`about`.
    """
    return _rotated(m, theta, new_pair(ws, m.shape[0]), new_table(ws, m))


@kernel
def _rotated(m: np.ndarray, theta: np.ndarray, XY: np.ndarray, out: np.ndarray) -> np.ndarray:
    """:func:`rotated` into the zero table ``out``, with ``XY`` as scratch (as :func:`_about`)."""
    n1 = m.shape[0]
    K = m.shape[2]
    c, s = math.cos(theta[0]), math.sin(theta[0])
    X, Y = XY[0], XY[1]
    binomial_powers(c, s, X)  # (c x + s y)^p: x^a y^(p-a) -> X[p, a]
    binomial_powers(-s, c, Y)  # (-s x + c y)^q: x^b y^(q-b) -> Y[q, b]
    for p in range(n1):
        for q in range(n1 - p):
            for a in range(p + 1):
                for b in range(q + 1):
                    w = X[p, a] * Y[q, b]
                    i, j = a + b, p + q - a - b
                    for k in range(K):
                        out[p, q, k] += w * m[i, j, k]
    for p in range(n1):
        for q in range(n1 - p):
            g = 0.0
            if p > 0:
                g += p * out[p - 1, q + 1, 0]
            if q > 0:
                g -= q * out[p + 1, q - 1, 0]
            for k in range(1, K):
                out[p, q, k] += g * theta[k]
    return out


@inline_kernel
def scaled(
    m: np.ndarray, sx: np.ndarray, sy: np.ndarray, m00: np.ndarray, ws: Workspace | None = None
) -> np.ndarray:
    """Moments of ``(x / sx, y / sy)`` per unit ``m00``: ``m_pq / (m00 sx^p sy^q)``.

    With ``w = m00 sx^p sy^q``: ``d(m/w) = dm / w - (m/w) (dm00/m00 + p dsx/sx + q dsy/sy)``.
    ``ws``: as for :func:`about`.
    """
    return _scaled(m, sx, sy, m00, new_table(ws, m))


@kernel
def _scaled(
    m: np.ndarray, sx: np.ndarray, sy: np.ndarray, m00: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """:func:`scaled` into ``out`` (as :func:`_about`)."""
    n1 = m.shape[0]
    K = m.shape[2]
    for p in range(n1):
        for q in range(n1 - p):
            w = m00[0] * sx[0] ** p * sy[0] ** q
            v = m[p, q, 0] / w
            out[p, q, 0] = v
            for k in range(1, K):
                dlog = m00[k] / m00[0] + p * sx[k] / sx[0] + q * sy[k] / sy[0]
                out[p, q, k] = m[p, q, k] / w - v * dlog
    return out
