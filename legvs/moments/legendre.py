"""Legendre polynomials and Legendre moments (Tamtsia et al. 2012, eqs. 5-13, 17).

``P_n(x) = sum_k a_nk x^k`` (eq. 5) with, for ``n - k`` even,
``a_nk = (-1)^((n-k)/2) 2^-n (n+k)! / (((n-k)/2)! ((n+k)/2)! k!)`` (eq. 6 as it should read:
the text's ``(n-k)!`` in the numerator is a transcription error; see ``docs/paper-errata.md``).
Legendre moments ``lambda_pq = c_pq sum_ij a_pi a_qj m_ij`` (eq. 17), with
``c_pq = (2p + 1)(2q + 1) / 4`` (eq. 8). Applied to moments about a point ``c`` the same map
gives the central (``c`` = centroid, eq. 9/11) and shifted central (eq. 28) Legendre moments,
since ``P_p(x - c)`` expands into the moments ``(x - c)^i``.

The maps here are linear and act on any array whose first two axes are ``(p, q)``, so they
transform moment tables and their interaction matrices alike.
"""

from __future__ import annotations

from functools import lru_cache
from math import factorial

import numpy as np
import numpy.typing as npt

from legvs.core.jet import Workspace, new_table
from legvs.core.kernel import inline_kernel, kernel
from legvs.errors import expect


@lru_cache(maxsize=16)
def legendre_coefficients(order: int) -> np.ndarray:
    """``(n + 1, n + 1)`` lower-triangular array ``a[n, k]`` of eq. (6)."""
    a = np.zeros((order + 1, order + 1))
    for n in range(order + 1):
        for k in range(n % 2, n + 1, 2):
            h = (n - k) // 2
            a[n, k] = (
                (-1) ** h
                * factorial(n + k)
                / (2**n * factorial(h) * factorial((n + k) // 2) * factorial(k))
            )
    return a


@lru_cache(maxsize=16)
def normalization(order: int) -> np.ndarray:
    """``c[p, q] = (2p + 1)(2q + 1) / 4`` (eq. 8)."""
    k = 2.0 * np.arange(order + 1) + 1.0
    return np.outer(k, k) / 4.0


def legendre_polynomial(n: int, x: npt.ArrayLike) -> np.ndarray:
    """``P_n(x)`` from the coefficients of eq. (6)."""
    return np.polynomial.polynomial.polyval(np.asarray(x, float), legendre_coefficients(n)[n])


#: Highest order of the Legendre maps (the coefficients are compiled into the kernel).
MAX_ORDER = 16
_A = legendre_coefficients(MAX_ORDER)
_C = normalization(MAX_ORDER)


@inline_kernel
def legendre_transform(mu: np.ndarray, ws: Workspace | None = None) -> np.ndarray:
    """``lambda_pq = c_pq sum_{i<=p, j<=q} a_pi a_qj mu_ij`` (eq. 17) on ``(n1, n1, k)``.

    Linear in ``mu``, so it maps a table of jets (moments with their interaction matrices)
    as it maps a table of values. Entries with ``p + q >= n1`` are zero. ``ws``: an optional
    :func:`~legvs.core.jet.workspace` the result is taken from.
    """
    return _legendre_transform(mu, new_table(ws, mu))


@kernel
def _legendre_transform(mu: np.ndarray, out: np.ndarray) -> np.ndarray:
    """:func:`legendre_transform` into the zero table ``out`` (plain arrays: see
    :func:`legvs.moments.transforms._about`)."""
    n1 = mu.shape[0]
    K = mu.shape[2]
    for p in range(n1):
        for q in range(n1 - p):
            for i in range(p % 2, p + 1, 2):  # a_pi = 0 when p - i is odd
                for j in range(q % 2, q + 1, 2):
                    w = _C[p, q] * _A[p, i] * _A[q, j]
                    for k in range(K):
                        out[p, q, k] += w * mu[i, j, k]
    return out


def legendre_from_geometric(mu: np.ndarray, order: int | None = None) -> np.ndarray:
    """``lambda_pq = c_pq sum_{i<=p, j<=q} a_pi a_qj mu_ij`` (eq. 17) for ``p + q <= order``.

    Args:
        mu: Array whose first two axes index ``(i, j)`` (more axes, e.g. the 6 twist
            components of an interaction matrix, are carried along).
        order: Highest total order kept (default: the table's).

    Returns:
        Array of the same shape; entries with ``p + q > order`` are zero.
    """
    mu = np.asarray(mu, dtype=float)
    n1 = mu.shape[0]
    expect(n1 - 1 <= MAX_ORDER, "order", f"a moment order <= {MAX_ORDER}", n1 - 1)
    lam = legendre_transform(np.ascontiguousarray(mu.reshape(n1, n1, -1))).reshape(mu.shape)
    if order is not None:
        p, q = np.indices((n1, n1))
        lam[p + q > order] = 0.0
    return lam
