"""Least-squares solves shared by the servo law and the arm's differential kinematics."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from legvs.core.kernel import kernel


@kernel
def normal_equations_solve(
    A: np.ndarray, b: np.ndarray, damping: float, work: np.ndarray | None = None
) -> tuple[np.ndarray, bool]:
    """Solve ``(A^T A + mu^2 I) x = A^T b`` by Cholesky factorization.

    ``work``: an optional ``(2 n + 3, n)`` array for the matrix, its factor and the three
    vectors (``x`` is its last row), reused by a loop that solves many systems.

    Returns:
        ``(x, ok)``: ``ok`` is False when the matrix is not positive definite (``A`` rank
        deficient and ``mu = 0``); ``x`` is then meaningless.
    """
    m, n = A.shape
    # one allocation for M, its factor and the three vectors (each array costs ~40 ns)
    if work is None:
        work = np.zeros((2 * n + 3, n))
    else:
        work[:, :] = 0.0
    M, Lc, r, y, x = work[:n], work[n : 2 * n], work[2 * n], work[2 * n + 1], work[2 * n + 2]
    # M = A^T A + mu^2 I (its lower triangle, all the factorization reads) and r = A^T b,
    # by loops (numba's @ would need SciPy)
    for i in range(n):
        M[i, i] = damping * damping
        for k in range(m):
            r[i] += A[k, i] * b[k]
            for j in range(i + 1):
                M[i, j] += A[k, i] * A[k, j]
    # M = Lc Lc^T
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= Lc[j, k] * Lc[j, k]
        if not d > 0.0:
            return np.zeros(n), False
        Lc[j, j] = math.sqrt(d)
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = s / Lc[j, j]
    # Lc y = r, then Lc^T x = y
    for i in range(n):
        s = r[i]
        for k in range(i):
            s -= Lc[i, k] * y[k]
        y[i] = s / Lc[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= Lc[k, i] * x[k]
        x[i] = s / Lc[i, i]
    return x, True


def damped_solve(
    A: np.ndarray, b: np.ndarray, damping: float = 0.0, rcond: float = 1e-6
) -> np.ndarray:
    """``x = (A^T A + mu^2 I)^-1 A^T b``: the damped least-squares solution of ``A x = b``.

    With ``mu = 0`` this is the plain least-squares solution; when ``A^T A`` is singular the
    truncated SVD pseudo-inverse (singular values below ``rcond * s_max`` dropped) is used.

    Args:
        A: ``(m, n)`` matrix; b: ``(m,)`` right-hand side; damping: ``mu`` (>= 0).
    """
    A = np.ascontiguousarray(A, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    x, ok = normal_equations_solve(A, b, float(damping))
    return x if ok else truncated_solve(A, b, rcond)


def condition_numbers(A: npt.ArrayLike) -> np.ndarray:
    """``s_max / s_min`` of each matrix of an ``(..., m, n)`` stack (inf when rank deficient).

    Returns:
        Array of shape ``(...)`` (a 0-d array for one matrix).
    """
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return np.zeros(A.shape[:-2])
    sv = np.linalg.svd(A, compute_uv=False)  # batched over the leading axes
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sv[..., -1] > 0, sv[..., 0] / sv[..., -1], math.inf)


def truncated_solve(A: np.ndarray, b: np.ndarray, rcond: float = 1e-6) -> np.ndarray:
    """``A^+ b`` with singular values below ``rcond * s_max`` dropped."""
    return np.linalg.pinv(A, rcond=rcond) @ b
