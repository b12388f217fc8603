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
    m = moments.m
    n = moments.order
    P = np.zeros((n + 3, n + 3))
    P[1:-1, 1:-1] = m

    # m(dp, dq)[p, q] = m_{p+dp, q+dq}, zero outside the table (negative indices give 0 by
    # the factors p or q that multiply them).
    def sh(dp: int, dq: int) -> np.ndarray:
        return P[1 + dp : n + 2 + dp, 1 + dq : n + 2 + dq]

    p, q = _indices(n)
    delta = 1.0 if moments.dense else 0.0
    k = p + q + 3.0 * delta
    m0 = m
    L = np.empty((n + 1, n + 1, 6))
    L[..., 0] = -p * (A * m0 + B * sh(-1, 1) + C * sh(-1, 0)) - delta * A * m0
    L[..., 1] = -q * (A * sh(1, -1) + B * m0 + C * sh(0, -1)) - delta * B * m0
    L[..., 2] = k * (A * sh(1, 0) + B * sh(0, 1) + C * m0) - delta * C * m0
    L[..., 3] = k * sh(0, 1) + q * sh(0, -1)
    L[..., 4] = -k * sh(1, 0) - p * sh(-1, 0)
    L[..., 5] = p * sh(-1, 1) - q * sh(1, -1)
    L[p + q >= n] = np.nan
    return L
