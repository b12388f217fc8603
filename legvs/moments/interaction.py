"""Interaction matrices ``L_m`` of raw geometric moments: ``d m_pq / dt = L_m v``.

``v = (vx, vy, vz, wx, wy, wz)`` is the camera twist in the camera frame; the target lies on
the plane ``1/Z = A x + B y + C``. Derivation in ``docs/derivations.md``: each image point
moves with ``x' = L_x v``; the discrete moment's derivative is ``sum (p x^(p-1) y^q x' +
q x^p y^(q-1) y')``, and the dense one adds the divergence ``dx'/dx + dy'/dy =
-A vx - B vy + (3A x + 3B y + 2C) vz + 3y wx - 3x wy`` under the integral. With
``k = p + q`` (points) or ``k = p + q + 3`` (regions) and ``delta`` 0 or 1:

    vx: -p (A m_pq + B m_{p-1,q+1} + C m_{p-1,q}) - delta A m_pq
    vy: -q (A m_{p+1,q-1} + B m_pq + C m_{p,q-1}) - delta B m_pq
    vz:  k (A m_{p+1,q} + B m_{p,q+1} + C m_pq) - delta C m_pq
    wx:  k m_{p,q+1} + q m_{p,q-1}
    wy: -k m_{p+1,q} - p m_{p-1,q}
    wz:  p m_{p-1,q+1} - q m_{p+1,q-1}
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import numpy.typing as npt

from legvs.moments.geometric import Moments


@lru_cache(maxsize=16)
def _indices(n: int) -> tuple[np.ndarray, np.ndarray]:
    p, q = np.indices((n + 1, n + 1))
    return p.astype(float), q.astype(float)


def _formula(m: np.ndarray, dense: bool, A: float, B: float, C: float) -> np.ndarray:
    """The table above, evaluated on an ``(n + 1, n + 1)`` moment table ``m``."""
    n = m.shape[0] - 1
    P = np.zeros((n + 3, n + 3))
    P[1:-1, 1:-1] = m

    # m(dp, dq)[p, q] = m_{p+dp, q+dq}, zero outside the table (negative indices give 0 by
    # the factors p or q that multiply them).
    def sh(dp: int, dq: int) -> np.ndarray:
        return P[1 + dp : n + 2 + dp, 1 + dq : n + 2 + dq]

    p, q = _indices(n)
    delta = 1.0 if dense else 0.0
    k = p + q + 3.0 * delta
    L = np.empty((n + 1, n + 1, 6))
    L[..., 0] = -p * (A * m + B * sh(-1, 1) + C * sh(-1, 0)) - delta * A * m
    L[..., 1] = -q * (A * sh(1, -1) + B * m + C * sh(0, -1)) - delta * B * m
    L[..., 2] = k * (A * sh(1, 0) + B * sh(0, 1) + C * m) - delta * C * m
    L[..., 3] = k * sh(0, 1) + q * sh(0, -1)
    L[..., 4] = -k * sh(1, 0) - p * sh(-1, 0)
    L[..., 5] = p * sh(-1, 1) - q * sh(1, -1)
    return L


@lru_cache(maxsize=32)
def _operator(n: int, dense: bool) -> tuple[np.ndarray, np.ndarray]:
    """``L`` is linear in ``m`` and affine in ``(A, B, C)``: ``L = G @ (m (x) (1, A, B, C))``.

    ``G`` (``(n+1)^2 6, 4 (n+1)^2``) is built by evaluating :func:`_formula` on unit tables,
    so the formula stays the only statement of the maths; applying ``G`` is one product.
    """
    n1 = n + 1
    cols = []
    for plane in ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        base = plane == (0.0, 0.0, 0.0)
        for k in range(n1 * n1):
            e = np.zeros(n1 * n1)
            e[k] = 1.0
            L = _formula(e.reshape(n1, n1), dense, *plane)
            if not base:
                L = L - _formula(e.reshape(n1, n1), dense, 0.0, 0.0, 0.0)
            cols.append(L.ravel())
    G = np.array(cols).T
    p, q = np.indices((n1, n1))
    unknown = (p + q >= n)[..., None] & np.ones(6, dtype=bool)
    G.flags.writeable = False
    unknown.flags.writeable = False
    return G, unknown


def moment_interaction(moments: Moments, plane: npt.ArrayLike) -> np.ndarray:
    """Interaction matrices of all moments of order ``<= n - 1`` of an order-``n`` table.

    Args:
        moments: Moment table of order ``n`` (the rows of order ``n - 1`` need ``m`` up to
            order ``n``).
        plane: ``(A, B, C)`` of the target plane ``1/Z = A x + B y + C`` [1/m].

    Returns:
        ``(n + 1, n + 1, 6)`` array ``L[p, q] = L_{m_pq}``; entries with ``p + q >= n`` are NaN
        (they would need moments of order ``n + 1``).
    """
    A, B, C = (float(c) for c in np.asarray(plane, dtype=float).reshape(3))
    n = moments.order
    G, unknown = _operator(n, moments.dense)
    m = moments.m.ravel()
    L = (G @ np.concatenate([m, A * m, B * m, C * m])).reshape(n + 1, n + 1, 6)
    L[unknown] = np.nan
    return L
