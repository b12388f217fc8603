"""Regions bounded by smooth closed parametric curves, and their exact image moments.

A curve ``c(t) = (X(t), Y(t))``, ``t in [0, 2 pi)``, periodic and smooth, bounds a region
on the plane ``z_o = 0``. Its image ``x(t)`` under the camera's homography
(:mod:`legvs.moments.planar`) is again smooth and periodic, and the divergence theorem with
``F = x^p y^q (x, y)`` (``div F = (p + q + 2) x^p y^q``) gives

    m_pq = 1 / (p + q + 2)  ∮ x^p y^q (x y' - y x') dt.

The integrand is smooth and periodic, so the trapezoid rule on ``N`` equispaced ``t``
converges geometrically in ``N`` (for an analytic curve, like ``rho^-N``), while a polygon
with ``N`` vertices converges like ``N^-2``. The rule with the even nodes alone (``N / 2``
nodes) comes for free: ``N`` is doubled until the two agree to the tolerance relative to
the moment of the absolute integrand, so the returned ``N``-node value is better than the
tolerance (its error is about the square of the half rule's). The node count reached is
kept, so a servo loop pays for the adaptation once. ``reports/dense-targets.md`` has the
measured convergence and cost.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from legvs.core.kernel import kernel
from legvs.errors import DegenerateError, TargetLost, expect
from legvs.moments.geometric import Moments
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.planar import plane_homography

#: ``t -> (c(t), c'(t))``, both ``(N, 2)`` [m], [m/rad].
CurveFunction = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@kernel(loop=True)
def curve_sums(
    c: np.ndarray, dc: np.ndarray, H: np.ndarray, order: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Trapezoid rule of the integral above on ``N`` equispaced samples of one period.

    Each plane sample ``c_k`` (tangent ``c'_k``) is mapped through the homography ``H``:
    ``P = H (X, Y, 1)``, ``dP = H (dX, dY, 0)``, ``x = P_x / P_z``, and
    ``x y' - y x' = (P_x dP_y - P_y dP_x) / P_z^2``.

    Returns:
        ``(m, half, scale, z_min)``: the signed table with ``N`` nodes, with the ``N / 2``
        even nodes, the sum of absolute terms (error scale) and the smallest ``P_z``.
    """
    n1 = order + 1
    m = np.zeros((n1, n1))
    half = np.zeros((n1, n1))
    scale = np.zeros((n1, n1))
    xp = np.empty(n1)
    yp = np.empty(n1)
    w0 = 2.0 * np.pi / c.shape[0]
    z_min = np.inf
    for k in range(c.shape[0]):
        X, Y, dX, dY = c[k, 0], c[k, 1], dc[k, 0], dc[k, 1]
        Px = H[0, 0] * X + H[0, 1] * Y + H[0, 2]
        Py = H[1, 0] * X + H[1, 1] * Y + H[1, 2]
        Pz = H[2, 0] * X + H[2, 1] * Y + H[2, 2]
        dPx = H[0, 0] * dX + H[0, 1] * dY
        dPy = H[1, 0] * dX + H[1, 1] * dY
        z_min = min(z_min, Pz)
        w = w0 * (Px * dPy - Py * dPx) / (Pz * Pz)
        xp[0] = 1.0
        yp[0] = 1.0
        for i in range(1, n1):
            xp[i] = xp[i - 1] * Px / Pz
            yp[i] = yp[i - 1] * Py / Pz
        even = k % 2 == 0
        for p in range(n1):
            for q in range(n1 - p):
                v = xp[p] * yp[q] * w
                m[p, q] += v
                scale[p, q] += abs(v)
                if even:
                    half[p, q] += 2.0 * v
    for p in range(n1):
        for q in range(n1 - p):
            d = p + q + 2.0
            m[p, q] /= d
            half[p, q] /= d
            scale[p, q] /= d
    return m, half, scale, z_min


@dataclass
class ClosedCurve:
    """A smooth closed curve on the plane ``z_o = 0``, bounding a region.

    Attributes:
        function: ``t -> (c(t), c'(t))`` on ``[0, 2 pi)``, periodic, smooth, simple.
        name: Name in messages.
        tol: Relative accuracy of the moments.
        nodes: Current node count (doubled on demand, kept between calls).
        max_nodes: Beyond this, :class:`~legvs.errors.DegenerateError`.
    """

    function: CurveFunction
    name: str = "curve"
    tol: float = 1e-10
    nodes: int = 64
    max_nodes: int = 1 << 14
    _cache: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        expect(0 < self.tol < 1, f"{self.name}.tol", "a relative tolerance in (0, 1)", self.tol)
        expect(
            self.nodes >= 8 and self.nodes % 2 == 0,
            f"{self.name}.nodes",
            "an even N >= 8",
            self.nodes,
        )

    def samples(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(c, c')`` at ``n`` equispaced parameters (cached: they do not depend on the pose)."""
        if n not in self._cache:
            t = np.arange(n) * (2 * np.pi / n)
            c, dc = self.function(t)
            self._cache[n] = (np.asarray(c, dtype=float), np.asarray(dc, dtype=float))
        return self._cache[n]

    def _moments(self, H: np.ndarray, order: int) -> np.ndarray:
        while True:
            c, dc = self.samples(self.nodes)
            m, half, scale, z_min = curve_sums(c, dc, H, order)
            if not z_min > 1e-9:
                raise TargetLost(f"{self.name}: curve point behind the camera (Z = {z_min:.3g} m)")
            if np.all(np.abs(m - half) <= self.tol * scale):
                return m * np.sign(m[0, 0])
            if self.nodes >= self.max_nodes:
                raise DegenerateError(
                    f"{self.name}: moments not converged to {self.tol:g} with "
                    f"{self.nodes} nodes (curve not smooth, or seen nearly edge-on)"
                )
            self.nodes *= 2

    def moments(self, T_co: pin.SE3, order: int) -> Moments:
        """Moments of the region's image in normalized coordinates, to ``tol`` relative.

        Args:
            T_co: Pose of the object frame in the camera frame.
            order: Highest total order.

        Raises:
            TargetLost: when a curve point is behind the camera.
        """
        return Moments(self._moments(plane_homography(T_co), order), "region")

    def plane_moments(self, order: int) -> Moments:
        """Moments of the region on its own plane [m]."""
        return Moments(self._moments(np.eye(3), order), "region")

    def polygon(self, n: int) -> np.ndarray:
        """``(n, 2)`` vertices at equispaced parameters (drawing, meshes, comparisons)."""
        return self.samples(n)[0].copy()

    def check_simple(self, n: int = 512) -> None:
        """Raise :class:`~legvs.errors.InputError` if the curve's ``n``-gon self-intersects."""
        MultiPolygon.from_rings(self.polygon(n), what=self.name)


def _rigid(c: np.ndarray, dc: np.ndarray, center, angle: float):
    ca, sa = np.cos(angle), np.sin(angle)
    R = np.array([[ca, -sa], [sa, ca]])
    return c @ R.T + np.asarray(center, dtype=float), dc @ R.T


def ellipse(
    a: float, b: float, center=(0.0, 0.0), angle: float = 0.0, name: str = "ellipse"
) -> ClosedCurve:
    """Ellipse of semi-axes ``a``, ``b`` [m], turned by ``angle`` [rad]: ``(a cos t, b sin t)``."""
    expect(a > 0 and b > 0, f"{name}.axes", "positive semi-axes in metres", (a, b))

    def f(t: np.ndarray):
        c = np.c_[a * np.cos(t), b * np.sin(t)]
        dc = np.c_[-a * np.sin(t), b * np.cos(t)]
        return _rigid(c, dc, center, angle)

    return ClosedCurve(f, name)


def polar_curve(
    radius: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    center=(0.0, 0.0),
    angle: float = 0.0,
    name: str = "curve",
) -> ClosedCurve:
    """Star-shaped curve ``r(t) (cos t, sin t)`` from ``t -> (r(t), r'(t))`` [m], ``r > 0``."""

    def f(t: np.ndarray):
        r, dr = radius(t)
        ct, st = np.cos(t), np.sin(t)
        c = np.c_[r * ct, r * st]
        dc = np.c_[dr * ct - r * st, dr * st + r * ct]
        return _rigid(c, dc, center, angle)

    curve = ClosedCurve(f, name)
    r, _ = radius(np.linspace(0, 2 * np.pi, 1024, endpoint=False))
    expect(bool(np.min(r) > 0), f"{name}.radius", "a radius > 0 everywhere", float(np.min(r)))
    return curve


def superellipse(
    a: float,
    b: float,
    exponent: int = 4,
    center=(0.0, 0.0),
    angle: float = 0.0,
    name: str = "superellipse",
) -> ClosedCurve:
    """``|X/a|^n + |Y/b|^n = 1`` for an even integer ``n``, in polar form.

    ``r(t) = (cos^n t / a^n + sin^n t / b^n)^(-1/n)`` is analytic for even ``n`` (the usual
    ``|cos t|^(2/n)`` parametrization is not, and would converge only algebraically).
    """
    expect(a > 0 and b > 0, f"{name}.axes", "positive semi-axes in metres", (a, b))
    n = exponent
    expect(
        isinstance(n, int | np.integer) and n >= 2 and n % 2 == 0,
        f"{name}.exponent",
        "an even integer >= 2",
        n,
    )

    def radius(t: np.ndarray):
        ct, st = np.cos(t), np.sin(t)
        g = ct**n / a**n + st**n / b**n
        dg = n * (-(ct ** (n - 1)) * st / a**n + st ** (n - 1) * ct / b**n)
        r = g ** (-1.0 / n)
        return r, -r * dg / (n * g)

    return polar_curve(radius, center, angle, name)


def fourier_star(
    radius: float,
    harmonics: list[tuple[int, float, float]],
    center=(0.0, 0.0),
    angle: float = 0.0,
    name: str = "fourier_star",
) -> ClosedCurve:
    """``r(t) = radius (1 + sum_k a_k cos(n_k t - phi_k))`` for ``(n_k, a_k, phi_k)``.

    Analytic, so the trapezoid rule converges geometrically. With several harmonics it has
    no symmetry (e.g. ``[(3, 0.22, 0), (2, 0.12, 0.5)]``: a non-convex three-lobed bean).
    """
    expect(radius > 0, f"{name}.radius", "a positive radius in metres", radius)
    for n, a, _ in harmonics:
        expect(isinstance(n, int | np.integer) and n >= 1, f"{name}.harmonics", "integers >= 1", n)
        expect(np.isfinite(a), f"{name}.harmonics", "finite amplitudes", a)

    def r(t: np.ndarray):
        v = np.ones_like(t)
        dv = np.zeros_like(t)
        for n, a, phi in harmonics:
            v = v + a * np.cos(n * t - phi)
            dv = dv - a * n * np.sin(n * t - phi)
        return radius * v, radius * dv

    return polar_curve(r, center, angle, name)


def rounded_star(
    radius: float,
    amplitude: float,
    arms: int = 5,
    center=(0.0, 0.0),
    angle: float = 0.0,
    name: str = "rounded_star",
) -> ClosedCurve:
    """``r(t) = radius (1 + amplitude cos(arms t))``: non-convex when
    ``amplitude (arms^2 - 1) > 1`` roughly (the curvature changes sign)."""
    expect(0 <= amplitude < 1, f"{name}.amplitude", "an amplitude in [0, 1)", amplitude)
    expect(
        isinstance(arms, int | np.integer) and arms >= 2, f"{name}.arms", "an integer >= 2", arms
    )
    return fourier_star(radius, [(arms, amplitude, 0.0)], center, angle, name)
