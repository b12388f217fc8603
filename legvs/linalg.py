"""Least-squares solves shared by the servo law and the arm's differential kinematics."""

from __future__ import annotations

import numpy as np


def damped_solve(
    A: np.ndarray, b: np.ndarray, damping: float = 0.0, rcond: float = 1e-6
) -> np.ndarray:
    """``x = (A^T A + mu^2 I)^-1 A^T b``: the damped least-squares solution of ``A x = b``.

    With ``mu = 0`` this is the plain least-squares solution; when ``A^T A`` is singular the
    truncated SVD pseudo-inverse (singular values below ``rcond * s_max`` dropped) is used.

    Args:
        A: ``(m, n)`` matrix; b: ``(m,)`` right-hand side; damping: ``mu`` (>= 0).
    """
    AtA = A.T @ A
    if damping > 0:
        AtA = AtA + damping**2 * np.eye(A.shape[1])
    try:
        return np.linalg.solve(AtA, A.T @ b)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(A, rcond=rcond) @ b


def truncated_solve(A: np.ndarray, b: np.ndarray, rcond: float = 1e-6) -> np.ndarray:
    """``A^+ b`` with singular values below ``rcond * s_max`` dropped."""
    return np.linalg.pinv(A, rcond=rcond) @ b
