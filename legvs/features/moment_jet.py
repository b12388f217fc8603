"""Moments carried with their interaction matrices, and the moment transforms features use.

Every feature is a function of the raw moments ``m_pq``; seeding a :class:`~legvs.features.jet.Jet`
with ``(m, L_m)`` and applying the transforms below (centring about a point, scaling,
Legendre change of basis) gives each derived moment together with its exact interaction
matrix.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from legvs.features.jet import Jet
from legvs.moments.geometric import (
    Moments,
    rotation_matrix,
    shift_matrix,
    table_indices,
    triangle_mask,
)
from legvs.moments.interaction import moment_interaction
from legvs.moments.legendre import legendre_from_geometric


def moment_jet(moments: Moments, plane: npt.ArrayLike) -> Jet:
    """Raw moments of order ``<= n - 1`` with their interaction matrices.

    Args:
        moments: Table of order ``n``.
        plane: ``(A, B, C)`` [1/m].

    Returns:
        Jet with ``v`` of shape ``(n, n)`` (order ``n - 1``) and ``d = L_m`` of shape ``(n, n, 6)``.
    """
    n = moments.order
    L = moment_interaction(moments, plane)[:n, :n]
    mask = triangle_mask(n - 1)
    return Jet(np.where(mask, moments.m[:n, :n], 0.0), np.where(mask[..., None], L, 0.0))


def about(mj: Jet, cx: Jet, cy: Jet) -> Jet:
    """Moments about the point ``(cx, cy)``: ``mu_pq = sum (x - cx)^p (y - cy)^q``.

    The value is the binomial shift ``S(cx) m S(cy)^T``; its derivative adds
    ``d mu_pq / d cx = -p mu_{p-1,q}`` and ``d mu_pq / d cy = -q mu_{p,q-1}`` to the shifted
    ``L_m``, exactly, for any centre (centroid or not).
    """
    n = mj.v.shape[0] - 1
    n1 = n + 1
    mask = triangle_mask(n)
    # vec(Sx M Sy^T) = (Sx kron Sy) vec(M): value and the 6 derivatives in one product.
    Sx, Sy = shift_matrix(float(cx.v), n), shift_matrix(float(cy.v), n)
    K = (Sx[:, None, :, None] * Sy[None, :, None, :]).reshape(n1 * n1, n1 * n1)
    vd = K @ np.concatenate([mj.v.reshape(n1 * n1, 1), mj.d.reshape(n1 * n1, 6)], axis=1)
    mu = vd[:, 0].reshape(n1, n1) * mask
    d = vd[:, 1:].reshape(n1, n1, 6)
    p, q = table_indices(n)
    mu_pm = np.zeros_like(mu)
    mu_pm[1:, :] = mu[:-1, :]  # mu_{p-1, q}
    mu_qm = np.zeros_like(mu)
    mu_qm[:, 1:] = mu[:, :-1]  # mu_{p, q-1}
    d = d - (p * mu_pm)[..., None] * cx.d - (q * mu_qm)[..., None] * cy.d
    return Jet(mu, d * mask[..., None])


def scaled(mu: Jet, sx: Jet, sy: Jet, m00: Jet) -> Jet:
    """Moments of ``(x / sx, y / sy)`` per unit ``m00``: ``mu_pq / (m00 sx^p sy^q)``."""
    p, q = table_indices(mu.v.shape[0] - 1)
    return mu / ((sx**p) * (sy**q) * m00)


def legendre(mu: Jet) -> Jet:
    """Legendre moments (eq. 17) of a (centred, shifted or scaled) geometric table."""
    return Jet(legendre_from_geometric(mu.v), legendre_from_geometric(mu.d))


def rotated(mu: Jet, theta: Jet) -> Jet:
    """Moments of the coordinates rotated by ``-theta``: ``z' = z e^(-i theta)``.

    ``theta`` is typically the target's own orientation, so the result is invariant to
    rotations about the optical axis. Derivative: the fixed-angle map applied to ``L_mu``,
    plus ``d mu'_pq / d theta = p mu'_{p-1,q+1} - q mu'_{p+1,q-1}``.
    """
    n = mu.v.shape[0] - 1
    R = rotation_matrix(float(theta.v), n)
    n1 = n + 1
    mask = triangle_mask(n)
    v = np.where(mask, (R @ mu.v.ravel()).reshape(n1, n1), 0.0)
    d = (R @ mu.d.reshape(n1 * n1, 6)).reshape(n1, n1, 6)
    P = np.zeros((n + 3, n + 3))
    P[1:-1, 1:-1] = v
    p, q = table_indices(n)
    dtheta = p * P[0:n1, 2 : n1 + 2] - q * P[2 : n1 + 2, 0:n1]
    d = d + dtheta[..., None] * theta.d
    return Jet(v, np.where(mask[..., None], d, 0.0))
