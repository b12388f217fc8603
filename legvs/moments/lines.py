"""Exact moments of a piecewise-constant density whose jumps lie on a few straight lines.

The jump edges of a printed image (:func:`legvs.moments.raster.jump_edges`) lie on its grid
lines: ``W + 1`` vertical and ``H + 1`` horizontal lines of the plane carry every one of
them. A homography maps a plane line to an image line ``x = x_l + t e_l`` (``x_l`` a point,
``e_l`` a unit direction, ``t`` the abscissa along it), on which the form of Green's
theorem is constant, ``x dy - y dx = c_l dt`` with ``c_l = x_l × e_l = x_l e_l,y - y_l
e_l,x``. An edge of jump ``w`` from abscissa ``t_a`` to ``t_b`` thus adds (the term of
:func:`legvs.moments.geometric.edge_moments`)

    w c_l / (p + q + 2) ∫_{t_a}^{t_b} (x_l + t e_x)^p (y_l + t e_y)^q dt
    = w c_l / (p + q + 2) Σ_{i<=p, j<=q} C(p, i) C(q, j) x_l^(p-i) e_x^i y_l^(q-j) e_y^j
      (t_b^k - t_a^k) / k,   k = i + j + 1.

Summed over the edges of one line, only the power sums ``S_l,k = Σ_v ω_v t_v^k`` (``k = 1
.. n + 1``) over the line's distinct vertices ``v`` remain, the vertex weight ``ω_v`` being
the jumps of the edges that end at ``v`` minus those of the edges that start there:

    m_pq = Σ_l c_l / (p + q + 2) Σ_{i<=p, j<=q} C(p, i) C(q, j) x_l^(p-i) e_x^i y_l^(q-j) e_y^j
           S_l,i+j+1 / (i + j + 1).

This is an identity between polynomials, not a quadrature: the moments are those of
:func:`~legvs.moments.geometric.edge_moments` to rounding, under any view. A view costs one
projection and ``n + 1`` products per vertex (about ``(H + 1)(W + 1)`` on each family of
lines for a photograph) and ``C(n + 4, 4)`` products per line, where the edges cost
``n // 2 + 1`` quadrature nodes per edge with the ``(n + 1)(n + 2) / 2`` monomials at each.
``x_l`` is the middle of the line's image, so ``|t|`` stays within half its length.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
import numpy.typing as npt

from legvs.core.kernel import kernel
from legvs.errors import TargetLost


@dataclass(frozen=True)
class GridLines:
    """Directed axis-aligned edges as weighted vertices on the plane lines that carry them.

    Line ``l`` is ``X = value[l]`` (``axis[l] == 0``, abscissa ``Y``) or ``Y = value[l]``
    (``axis[l] == 1``, abscissa ``X``); its vertices are ``s[offsets[l]:offsets[l + 1]]``
    (abscissae [m], increasing) with the weights ``omega`` of the same slice.

    Attributes:
        axis: ``(L,)`` 0 for a line of constant ``X``, 1 for constant ``Y``.
        value: ``(L,)`` the constant coordinate [m].
        offsets: ``(L + 1,)`` slices of ``s`` and ``omega``.
        s: ``(V,)`` vertex abscissae along their line [m].
        omega: ``(V,)`` vertex weights: jumps of the edges ending there minus those starting.
    """

    axis: np.ndarray
    value: np.ndarray
    offsets: np.ndarray
    s: np.ndarray
    omega: np.ndarray

    @classmethod
    def from_edges(
        cls, start: npt.ArrayLike, end: npt.ArrayLike, jump: npt.ArrayLike
    ) -> GridLines | None:
        """Group directed edges ``(E, 2)`` of jumps ``(E,)`` by line; None if one of them
        is neither vertical nor horizontal."""
        a = np.asarray(start, dtype=float)
        b = np.asarray(end, dtype=float)
        w = np.asarray(jump, dtype=float)
        vertical = a[:, 0] == b[:, 0]
        if not np.all(vertical | (a[:, 1] == b[:, 1])):
            return None
        axis = np.where(vertical, 0, 1)
        value = np.where(vertical, a[:, 0], a[:, 1])
        sa = np.where(vertical, a[:, 1], a[:, 0])
        sb = np.where(vertical, b[:, 1], b[:, 0])
        ax, val = np.r_[axis, axis], np.r_[value, value]
        s, om = np.r_[sa, sb], np.r_[-w, w]
        order = np.lexsort((s, val, ax))
        ax, val, s, om = ax[order], val[order], s[order], om[order]
        new = np.r_[True, (ax[1:] != ax[:-1]) | (val[1:] != val[:-1]) | (s[1:] != s[:-1])]
        first = np.flatnonzero(new)
        omega = np.add.reduceat(om, first) if len(om) else om
        ax, val, s = ax[first], val[first], s[first]
        keep = omega != 0.0
        ax, val, s, omega = ax[keep], val[keep], s[keep], omega[keep]
        line = np.r_[True, (ax[1:] != ax[:-1]) | (val[1:] != val[:-1])]
        starts = np.flatnonzero(line)
        return cls(
            ax[starts].astype(np.int64),
            val[starts],
            np.r_[starts, len(s)].astype(np.int64),
            s,
            omega,
        )

    def moments(self, H: np.ndarray, order: int) -> np.ndarray:
        """Signed moment table ``(n + 1, n + 1)`` of the density seen through ``H``.

        Args:
            H: Plane-to-image homography (3x3): ``P = H (X, Y, 1)``, ``x = P_x / P_z``.
            order: Highest total order ``n``.

        Raises:
            TargetLost: when a vertex is not in front of the camera (``P_z <= 1e-9``).
        """
        m, z_min = line_sums(
            np.ascontiguousarray(H, dtype=float),
            self.axis,
            self.value,
            self.offsets,
            self.s,
            self.omega,
            _binomials(order),
        )
        if not z_min > 1e-9:
            raise TargetLost(f"target point behind the camera (min Z = {z_min:.3g} m)")
        return m


def _binomials(order: int) -> np.ndarray:
    """``B[n, k] = C(n, k)`` for ``n, k <= order``."""
    B = np.zeros((order + 1, order + 1))
    for n in range(order + 1):
        for k in range(n + 1):
            B[n, k] = comb(n, k)
    return B


@kernel(loop=True)
def line_sums(
    H: np.ndarray,
    axis: np.ndarray,
    value: np.ndarray,
    offsets: np.ndarray,
    s: np.ndarray,
    omega: np.ndarray,
    binom: np.ndarray,
) -> tuple[np.ndarray, float]:
    """The sums of the module docstring, line by line.

    Args:
        H: ``(3, 3)`` homography; axis, value, offsets, s, omega: a :class:`GridLines`;
        binom: ``(n + 1, n + 1)`` binomial coefficients (its size gives the order ``n``).

    Returns:
        ``(m, z_min)``: the signed table and the smallest ``P_z`` of a vertex.
    """
    n1 = binom.shape[0]
    m = np.zeros((n1, n1))
    S = np.zeros(n1 + 1)
    xe = np.empty((n1, n1))  # xe[p, i] = C(p, i) x_l^(p - i) e_x^i
    ye = np.empty((n1, n1))
    x0p = np.empty(n1)
    exp_ = np.empty(n1)
    y0p = np.empty(n1)
    eyp = np.empty(n1)
    z_min = np.inf
    for line in range(axis.shape[0]):
        lo, hi = offsets[line], offsets[line + 1]
        if axis[line] == 0:  # X = value, abscissa Y
            P0x, P0y, P0z = H[0, 0] * value[line], H[1, 0] * value[line], H[2, 0] * value[line]
            dx, dy, dz = H[0, 1], H[1, 1], H[2, 1]
        else:  # Y = value, abscissa X
            P0x, P0y, P0z = H[0, 1] * value[line], H[1, 1] * value[line], H[2, 1] * value[line]
            dx, dy, dz = H[0, 0], H[1, 0], H[2, 0]
        P0x += H[0, 2]
        P0y += H[1, 2]
        P0z += H[2, 2]
        za, zb = P0z + s[lo] * dz, P0z + s[hi - 1] * dz
        xa, ya = (P0x + s[lo] * dx) / za, (P0y + s[lo] * dy) / za
        xb, yb = (P0x + s[hi - 1] * dx) / zb, (P0y + s[hi - 1] * dy) / zb
        length = np.hypot(xb - xa, yb - ya)
        z_min = min(z_min, za, zb)
        if not length > 0.0:  # one vertex (weights cancelling to rounding): no extent
            continue
        ex, ey = (xb - xa) / length, (yb - ya) / length
        x0, y0 = 0.5 * (xa + xb), 0.5 * (ya + yb)
        for k in range(n1 + 1):
            S[k] = 0.0
        # t = (x - x0) . e = (P0 + s dP)_xy . e / (P0z + s dPz) - x0 . e
        a0, a1, t0 = P0x * ex + P0y * ey, dx * ex + dy * ey, x0 * ex + y0 * ey
        for v in range(lo, hi):
            z = P0z + s[v] * dz
            z_min = min(z_min, z)
            t = (a0 + s[v] * a1) / z - t0
            tk = omega[v]
            for k in range(1, n1 + 1):
                tk *= t
                S[k] += tk
        x0p[0] = exp_[0] = y0p[0] = eyp[0] = 1.0
        for i in range(1, n1):
            x0p[i] = x0p[i - 1] * x0
            exp_[i] = exp_[i - 1] * ex
            y0p[i] = y0p[i - 1] * y0
            eyp[i] = eyp[i - 1] * ey
        for p in range(n1):
            for i in range(p + 1):
                xe[p, i] = binom[p, i] * x0p[p - i] * exp_[i]
                ye[p, i] = binom[p, i] * y0p[p - i] * eyp[i]
        c = x0 * ey - y0 * ex
        for p in range(n1):
            for q in range(n1 - p):
                acc = 0.0
                for i in range(p + 1):
                    inner = 0.0
                    for j in range(q + 1):
                        inner += ye[q, j] * S[i + j + 1] / (i + j + 1)
                    acc += xe[p, i] * inner
                m[p, q] += c * acc / (p + q + 2)
    return m, z_min
