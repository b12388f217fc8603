"""Geometric moments ``m_pq`` of point sets, polygons and images, and centred moments.

All moments are taken in normalized image coordinates (see :mod:`legvs.camera.intrinsics`). A moment
table of order ``n`` is a ``(n + 1, n + 1)`` array ``M`` with ``M[p, q] = m_pq`` for
``p + q <= n`` and zeros elsewhere.

References:
    Chaumette, "Image moments: a general and useful set of features for visual servoing",
    IEEE T-RO 20(4), 2004. Steger, "On the calculation of arbitrary moments of polygons",
    TR FGBV-96-05, TU Munich, 1996.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import comb
from typing import Literal

import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.core.kernel import kernel
from legvs.errors import InputError, expect
from legvs.moments.transforms import about, rotated

#: Discrete sums over points, or integrals over a region (dense).
Kind = Literal["points", "region"]


@dataclass(frozen=True)
class Moments:
    """A table of geometric moments of one target.

    Attributes:
        m: ``(n + 1, n + 1)`` array, ``m[p, q] = m_pq`` for ``p + q <= n``.
        kind: ``"points"`` (discrete sums, ``m00 = N``) or ``"region"`` (integrals, ``m00`` =
            area in normalized units).
    """

    m: np.ndarray
    kind: Kind

    @property
    def order(self) -> int:
        """Highest total order ``p + q`` present in the table."""
        return self.m.shape[0] - 1

    @property
    def dense(self) -> bool:
        """True for region (integral) moments."""
        return self.kind == "region"


def _check_order(order: int) -> int:
    expect(isinstance(order, int | np.integer) and order >= 0, "order", "an integer >= 0", order)
    return int(order)


@lru_cache(maxsize=32)
def table_indices(order: int) -> tuple[np.ndarray, np.ndarray]:
    """``(p, q)`` index grids of an order-``n`` table (read-only, cached)."""
    p, q = np.indices((order + 1, order + 1))
    p.flags.writeable = False
    q.flags.writeable = False
    return p, q


@lru_cache(maxsize=32)
def triangle_mask(order: int) -> np.ndarray:
    """Boolean ``(n + 1, n + 1)`` mask of the entries with ``p + q <= n`` (read-only, cached)."""
    p, q = table_indices(order)
    mask = p + q <= order
    mask.flags.writeable = False
    return mask


def points_moments(xy: npt.ArrayLike, order: int) -> Moments:
    """Discrete moments ``m_pq = sum_k x_k^p y_k^q`` of a point set.

    Args:
        xy: ``(N, 2)`` normalized image coordinates.
        order: Highest total order ``p + q``.
    """
    order = _check_order(order)
    xy = np.asarray(xy, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) == 0:
        raise InputError(f"points: expected an (N, 2) array with N >= 1, got shape {xy.shape}")
    return Moments(power_sums(np.ascontiguousarray(xy), order), "points")


@kernel(loop=True)
def power_sums(xy: np.ndarray, order: int) -> np.ndarray:
    """``m[p, q] = sum_k x_k^p y_k^q`` for ``p + q <= order`` (zero elsewhere)."""
    n1 = order + 1
    m = np.zeros((n1, n1))
    for k in range(xy.shape[0]):
        xp = 1.0
        for p in range(n1):
            v = xp
            for q in range(n1 - p):
                m[p, q] += v
                v *= xy[k, 1]
            xp *= xy[k, 0]
    return m


@lru_cache(maxsize=16)
def _green_weights(order: int) -> np.ndarray:
    """``W[p, q, k, l] = C(k+l, l) C(p+q-k-l, q-l) / ((p+q+2)(p+q+1) C(p+q, p))``."""
    n = order + 1
    W = np.zeros((n, n, n, n))
    for p in range(n):
        for q in range(n - p):
            norm = (p + q + 2) * (p + q + 1) * comb(p + q, p)
            for k in range(p + 1):
                for j in range(q + 1):
                    W[p, q, k, j] = comb(k + j, j) * comb(p + q - k - j, q - j) / norm
    return W


def _power_pairs(a1: np.ndarray, a0: np.ndarray, order: int) -> np.ndarray:
    """``G[e, p, k] = a1[e]^k a0[e]^(p-k)`` for ``k <= p`` (0 otherwise)."""
    P1 = np.vander(a1, order + 1, increasing=True)
    P0 = np.vander(a0, order + 1, increasing=True)
    p, k = np.indices((order + 1, order + 1))
    G = P1[:, None, :] * P0[:, np.clip(p - k, 0, None)]
    return np.where(k <= p, G, 0.0)


_STEGER = "e,epk,eql,pqkl->pq"


@lru_cache(maxsize=64)
def _steger_path(n_vertices: int, order: int) -> list:
    """The contraction order ``einsum(optimize=True)`` picks for these shapes, found once
    (searching it took about 40 % of each call in a profiled free-flying loop)."""
    e, n = n_vertices, order + 1
    shapes = [np.empty(e), np.empty((e, n, n)), np.empty((e, n, n)), np.empty((n, n, n, n))]
    return np.einsum_path(_STEGER, *shapes, optimize="greedy")[0]


def polygon_moments(vertices: npt.ArrayLike, order: int) -> Moments:
    """Exact moments of a simple polygon's interior (Green's theorem, Steger 1996).

    ``m_pq = sum_i (x_{i-1} y_i - x_i y_{i-1}) sum_{k,l} W_pqkl x_i^k x_{i-1}^{p-k}
    y_i^l y_{i-1}^{q-l}``. Green's theorem gives a signed area; the result is multiplied
    by the sign of ``m00``, so either vertex orientation gives the same (positive-area)
    moments.

    Args:
        vertices: ``(N, 2)`` polygon vertices in normalized coordinates, N >= 3, not closed.
        order: Highest total order.
    """
    order = _check_order(order)
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise InputError(f"polygon: expected an (N, 2) array with N >= 3, got shape {v.shape}")
    x1, y1 = v[:, 0], v[:, 1]
    x0, y0 = np.roll(x1, 1), np.roll(y1, 1)
    cross = x0 * y1 - x1 * y0
    Gx = _power_pairs(x1, x0, order)
    Gy = _power_pairs(y1, y0, order)
    W = _green_weights(order)
    m = np.einsum(_STEGER, cross, Gx, Gy, W, optimize=_steger_path(len(v), order))
    if abs(m[0, 0]) < 1e-300:
        raise InputError("polygon: expected a polygon with non-zero area, got a degenerate one")
    m = m * np.sign(m[0, 0])
    return Moments(np.where(triangle_mask(order), m, 0.0), "region")


@lru_cache(maxsize=16)
def _gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes on ``[0, 1]`` and weights of the Gauss-Legendre rule exact to degree ``order``."""
    t, w = np.polynomial.legendre.leggauss(order // 2 + 1)
    return (t + 1.0) / 2.0, w / 2.0


def _powers(x: np.ndarray, order: int) -> np.ndarray:
    """``(N, order + 1)`` table of ``x^p``: ``np.vander(x, order + 1, increasing=True)``,
    the same products in the same order, one column at a time (``vander`` accumulates
    along the short axis, slow for the tens of thousands of nodes of an image).
    """
    V = np.empty((len(x), order + 1))
    V[:, 0] = 1.0
    for p in range(1, order + 1):
        np.multiply(V[:, p - 1], x, out=V[:, p])
    return V


def edge_moments(
    start: npt.ArrayLike, end: npt.ArrayLike, order: int, weights: npt.ArrayLike | None = None
) -> np.ndarray:
    """Green's-theorem sums over directed straight edges (the terms of
    :func:`polygon_moments`, one per edge, evaluated by quadrature).

    The divergence theorem with ``F = x^p y^q (x, y)`` gives ``m_pq = 1/(p+q+2) ∮ x^p y^q
    (x dy - y dx)``. On the edge ``e`` from ``a = (x0, y0)`` to ``b = (x1, y1)``, with
    ``(x, y) = a + t (b - a)``, ``x dy - y dx = (x0 y1 - x1 y0) dt`` is constant, so

        m_pq = sum_e w_e (x0 y1 - x1 y0) / (p + q + 2) ∫_0^1 x(t)^p y(t)^q dt,

    a polynomial of degree ``p + q <= n`` in ``t``, integrated exactly by the
    ``n // 2 + 1``-node Gauss-Legendre rule. This is the exact moment of any region whose
    boundary is the set of edges, each with the region on its left (positive orientation),
    whatever their order and however many rings they form (holes included); with weights
    ``w_e``, of the piecewise-constant density whose jump across edge ``e`` (left minus
    right) is ``w_e``. It equals :func:`polygon_moments`' closed form (Steger) to rounding
    and costs ``O(E n^2)`` instead of ``O(E n^4)``. No sign normalization.

    Args:
        start: ``(E, 2)`` first points of the edges (normalized coordinates).
        end: ``(E, 2)`` last points.
        order: Highest total order.
        weights: ``(E,)`` jumps across the edges, 1 by default.

    Returns:
        ``(n + 1, n + 1)`` signed table, zero for ``p + q > n``.
    """
    order = _check_order(order)
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    cross = a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]
    if weights is not None:
        cross = cross * np.asarray(weights, dtype=float)
    t, g = _gauss_legendre(order)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]  # (E, K, 2)
    w = (cross[:, None] * g[None, :]).ravel()
    Vx = _powers(pts[..., 0].ravel(), order)
    Vy = _powers(pts[..., 1].ravel(), order)
    p, q = table_indices(order)
    return np.where(triangle_mask(order), (Vx.T * w) @ Vy / (p + q + 2.0), 0.0)


def pixel_integrals(n_pix: int, c0: float, f: float, order: int) -> np.ndarray:
    """``(n_pix, order + 1)`` table of ``∫ x^p dx`` over each pixel's extent along one axis.

    Pixel ``i`` spans ``x in [(i - 0.5 - c0) / f, (i + 0.5 - c0) / f]`` (normalized), so the
    entry is ``(x1^(p+1) - x0^(p+1)) / (p + 1)``. The moments of an image are
    ``X^T I^T Y`` with ``X``, ``Y`` these tables of its columns and rows.

    Args:
        n_pix: Pixels along the axis; c0: principal point [pixel]; f: focal length [pixel].
        order: Highest power ``p``.
    """
    edges = (np.arange(n_pix + 1) - 0.5 - c0) / f
    P = _powers(edges, order + 1)[:, 1:]  # e^(p+1)
    return (P[1:] - P[:-1]) / np.arange(1, order + 2)


def image_moments(image: npt.ArrayLike, intrinsics: Intrinsics, order: int) -> Moments:
    """Moments of a binary or grey image, integrated exactly over each pixel's footprint.

    Pixel ``(i, j)`` covers ``x in [(i - 0.5 - u0)/px, (i + 0.5 - u0)/px]`` (likewise in y),
    so ``m_pq = sum_ij I_ji int x^p dx int y^q dy``: the moments of the pixelated shape,
    not of pixel centres. Any order (``cv2.moments`` stops at 3).

    Args:
        image: ``(H, W)`` array; boolean masks count 1 per pixel, grey levels weight it.
        intrinsics: Camera intrinsics (gives the normalized coordinates of each pixel).
        order: Highest total order.
    """
    order = _check_order(order)
    img = np.asarray(image)
    expect(img.ndim == 2, "image", "a 2-D (H, W) array", img.shape)
    img = img.astype(float)
    H, W = img.shape
    Xi = pixel_integrals(W, intrinsics.u0, intrinsics.px, order)
    Yi = pixel_integrals(H, intrinsics.v0, intrinsics.py, order)
    m = Xi.T @ img.T @ Yi
    return Moments(np.where(triangle_mask(order), m, 0.0), "region")


def central_moments(moments: Moments, center: tuple[float, float] | None = None) -> np.ndarray:
    """Moments about a point: ``mu_pq = sum (x - cx)^p (y - cy)^q`` (the centroid by default).

    Returns:
        ``(n + 1, n + 1)`` table of the same order as ``moments``.
    """
    m = moments.m
    if center is None:
        center = (m[1, 0] / m[0, 0], m[0, 1] / m[0, 0])
    cx, cy = (np.array([float(c)]) for c in center)  # jets without derivatives
    return about(np.ascontiguousarray(m, dtype=float)[..., None], cx, cy)[..., 0]


def rotated_moments(moments: Moments, theta: float) -> np.ndarray:
    """Moments of the coordinates rotated by ``-theta`` [rad] (``z e^(-i theta)``)."""
    m = np.ascontiguousarray(moments.m, dtype=float)[..., None]
    return rotated(m, np.array([float(theta)]))[..., 0]
