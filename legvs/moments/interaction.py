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

import numpy as np
import numpy.typing as npt

from legvs.core.kernel import inline_kernel, kernel
from legvs.moments.geometric import Moments


@inline_kernel
def _entry(m: np.ndarray, p: int, q: int) -> float:
    """``m_pq``, zero outside the table (negative indices are multiplied by ``p = 0`` or
    ``q = 0`` in the formula, so any value would do)."""
    n1 = m.shape[0]
    if p < 0 or q < 0 or p >= n1 or q >= n1:
        return 0.0
    return m[p, q]


@inline_kernel
def interaction_row(
    m: np.ndarray, dense: bool, A: float, B: float, C: float, p: int, q: int, out: np.ndarray
) -> None:
    """Write ``L_m_pq`` (the table above, six entries) into ``out`` (``(6,)``, or the
    derivative part of a jet), reading ``m`` up to order ``p + q + 1``."""
    delta = 1.0 if dense else 0.0
    k = p + q + 3.0 * delta
    mpq = m[p, q]
    out[0] = -p * (A * mpq + B * _entry(m, p - 1, q + 1) + C * _entry(m, p - 1, q))
    out[0] -= delta * A * mpq
    out[1] = -q * (A * _entry(m, p + 1, q - 1) + B * mpq + C * _entry(m, p, q - 1))
    out[1] -= delta * B * mpq
    out[2] = k * (A * _entry(m, p + 1, q) + B * _entry(m, p, q + 1) + C * mpq)
    out[2] -= delta * C * mpq
    out[3] = k * _entry(m, p, q + 1) + q * _entry(m, p, q - 1)
    out[4] = -k * _entry(m, p + 1, q) - p * _entry(m, p - 1, q)
    out[5] = p * _entry(m, p - 1, q + 1) - q * _entry(m, p + 1, q - 1)


@kernel(loop=True)
def interaction_table(m: np.ndarray, dense: bool, A: float, B: float, C: float) -> np.ndarray:
    """The table above on an ``(n + 1, n + 1)`` moment table: ``(n + 1, n + 1, 6)``.

    Rows with ``p + q >= n`` read moments of order ``n + 1`` as zero (they are not exact).
    """
    n1 = m.shape[0]
    L = np.zeros((n1, n1, 6))
    for p in range(n1):
        for q in range(n1 - p):
            interaction_row(m, dense, A, B, C, p, q, L[p, q])
    return L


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
    L = interaction_table(np.ascontiguousarray(moments.m, dtype=float), moments.dense, A, B, C)
    p, q = np.indices(L.shape[:2])
    L[p + q >= moments.order] = np.nan
    return L
