"""Legendre-moment feature sets: the paper's literal ``s_lambda`` and the package's set.

Both use the *shifted* central Legendre moments of Tamtsia et al. 2012 (eqs. 9, 28): the
Legendre moments about the point ``(xg - xs, yg - ys)``, i.e. of ``P_p(x - xg + xs)
P_q(y - yg + ys)``, with ``xs = rho sqrt(7.5 mu20 / m00)`` and ``ys = sigma sqrt(7.5 mu02 /
m00)`` (eq. 28 simplified, see ``docs/paper-errata.md``). The shift makes odd-order moments
non-zero for symmetric targets.

``legendre-paper`` takes eqs. (23), (28), (29) as literally as the text allows, on the raw
normalized coordinates. Legendre polynomials mix orders, so these features are not
invariant to depth (the ``vz`` entries of ``L_r1``, ``L_r2`` are large at the goal) and the
scheme loses the decoupling that eq. (30) shows.

``legendre`` (the package's set) realizes the paper's intent: the shifted coordinates are
normalized by the target's size, ``xi = (x - xg + xs) / s``, ``eta = (y - yg + ys) / s``,
``s = sqrt((mu20 + mu02) / m00)``, and the moments are divided by ``m00`` (Chong, Raveendran
& Mukundan 2004 normalize Legendre moments the same way). Every feature built from them is
invariant to 2-D translation and scale, hence to ``vx, vy, vz`` at fronto-parallel poses.
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from legvs.core.jet import (
    Workspace,
    div,
    lincomb,
    mul,
    new_jet,
    power,
    reset,
    scale,
    sqrt,
    workspace,
)
from legvs.core.kernel import inline_kernel, kernel
from legvs.errors import expect
from legvs.features.base import (
    FeatureSet,
    anisotropy,
    area,
    bound_state,
    centred,
    centroid,
    orientation_alpha,
    position_features,
    relative_angle,
    six_rows,
)
from legvs.moments.legendre import legendre_transform
from legvs.moments.transforms import about, rotated, scaled

ORIENTATIONS: tuple[str, ...] = ("auto", "alpha", "theta4")


@kernel
def shifted_moments(mj: np.ndarray, mu: np.ndarray, rho: float, sigma: float) -> np.ndarray:
    """Geometric moments about ``(xg - xs, yg - ys)`` (eq. 28); ``mu``: the centred moments."""
    m00 = mj[0, 0]
    xs = rho * sqrt(div(7.5 * mu[2, 0], m00))
    ys = sigma * sqrt(div(7.5 * mu[0, 2], m00))
    xg, yg = centroid(mj)
    return about(mj, xg - xs, yg - ys)


@inline_kernel
def beta_terms(phi: np.ndarray, ws: Workspace | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of ``beta`` (eq. 23): ``phi21 + phi03``, ``phi12 + phi30``."""
    num = lincomb(1.0, phi[2, 1], 1.0, phi[0, 3], new_jet(ws, phi[0, 0]))
    return num, lincomb(1.0, phi[1, 2], 1.0, phi[3, 0], new_jet(ws, phi[0, 0]))


@kernel
def ratio_invariants(phi: np.ndarray, a: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    """``r1 = Delta^3 / (a I3^2)``, ``r2 = (phi20 phi02 - phi11^2)^3 / (a^2 Delta1^2)`` (eq. 29).

    ``Delta = (phi20 - phi02)^2 + 4 phi11^2`` and ``Delta1 = (phi12 + phi30)^2 + (phi21 +
    phi03)^2`` (eq. 25); ``I3 = (phi03 - 3 phi21)^2 + (phi30 - 3 phi12)^2`` (the text's
    ``phi22`` in eq. 29 is read ``phi12``). ``a`` enters as ``a^k`` and ``a^(2 k)``.
    """
    d = phi[2, 0] - phi[0, 2]
    delta = mul(d, d) + 4.0 * mul(phi[1, 1], phi[1, 1])
    num, den = beta_terms(phi)
    delta1 = mul(den, den) + mul(num, num)
    u, w = phi[0, 3] - 3.0 * phi[2, 1], phi[3, 0] - 3.0 * phi[1, 2]
    i3 = mul(u, u) + mul(w, w)
    det = mul(phi[2, 0], phi[0, 2]) - mul(phi[1, 1], phi[1, 1])
    r1 = div(power(delta, 3.0), mul(power(a, k), mul(i3, i3)))
    r2 = div(power(det, 3.0), mul(power(a, 2.0 * k), mul(delta1, delta1)))
    return r1, r2


@inline_kernel
def theta4(mu: np.ndarray, ref: float, ws: Workspace | None = None) -> np.ndarray:
    """Order-4 orientation ``1/4 atan2(4 (mu31 - mu13), mu40 - 6 mu22 + mu04)`` [rad].

    The argument of the complex moment ``sum (x + i y)^4``: defined for 4-fold symmetric
    targets (the square), for which every moment of order <= 3 is rotation invariant.
    Period ``pi / 2``.
    """
    y = lincomb(1.0, mu[3, 1], -1.0, mu[1, 3], new_jet(ws, mu[0, 0]))
    y *= 4.0
    x = lincomb(1.0, mu[4, 0], -6.0, mu[2, 2], new_jet(ws, mu[0, 0]))
    lincomb(1.0, x, 1.0, mu[0, 4], x)
    return relative_angle(y, x, ref, 4, ws)


@inline_kernel
def orientation(
    mu: np.ndarray, order4: bool, ref: float, ws: Workspace | None = None
) -> np.ndarray:
    """The target's orientation: ``theta4`` if ``order4``, else ``alpha`` (eq. 2) [rad]."""
    if order4:
        return theta4(mu, ref, ws)
    return orientation_alpha(mu, ref, ws)


@inline_kernel
def normalized_legendre(
    mj: np.ndarray,
    mu: np.ndarray,
    theta: np.ndarray,
    rho: float,
    sigma: float,
    ws: Workspace | None = None,
) -> np.ndarray:
    """``Lambda_pq`` of ``(xi, eta)`` per unit ``m00`` (see :class:`LegendreFeatures`).

    ``mu``: the centred moments; ``ws``: an optional :func:`~legvs.core.jet.workspace`.
    """
    mu = rotated(mu, theta, ws)
    m00 = mj[0, 0]
    # each jet computed in place in one array (out= of the rules): -xs, -ys (the centre), s
    xs = scale(7.5, mu[2, 0], new_jet(ws, m00))
    sqrt(div(xs, m00, xs), xs)
    xs *= -rho
    ys = scale(7.5, mu[0, 2], new_jet(ws, m00))
    sqrt(div(ys, m00, ys), ys)
    ys *= -sigma
    s = lincomb(1.0, mu[2, 0], 1.0, mu[0, 2], new_jet(ws, m00))
    sqrt(div(s, m00, s), s)
    return legendre_transform(scaled(about(mu, xs, ys, ws), s, s, m00, ws), ws)


@kernel
def paper_phi(mj: np.ndarray, mu: np.ndarray, rho: float, sigma: float) -> np.ndarray:
    """Shifted central Legendre moments ``phi_pq`` (eqs. 9, 17, 28); ``mu`` centred."""
    return legendre_transform(shifted_moments(mj, mu, rho, sigma))


@kernel
def paper_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    rho: float,
    sigma: float,
    ref: float,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, bool]:
    """``[xn, yn, an, r1, r2, beta]`` of :class:`LegendrePaperFeatures` (eqs. 23, 28, 29;
    ``ws`` unused: the temporaries are new arrays)."""
    mj, mu, xn, yn, an = position_features(m, dense, plane, a_star, z_star, 3)
    phi = paper_phi(mj, mu, rho, sigma)
    r1, r2 = ratio_invariants(phi, area(mj, mu, dense), 1.0)
    num, den = beta_terms(phi)
    return six_rows(None, xn, yn, an, r1, r2, relative_angle(num, den, ref, 1))


@kernel
def legendre_core(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    rho: float,
    sigma: float,
    order4: bool,
    ref: float,
    ws: Workspace | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What every legendre set computes: ``(xn, yn, an, theta, Lambda)``, the normalized
    Legendre moments ``Lambda`` (of order 3, or 4 with ``theta4``) taken in the frame turned
    by the orientation ``theta``, every jet taken from the :func:`legendre_workspace` ``ws``
    (new arrays when None).

    The sets read ``Lambda`` up to order 3 and ``theta4`` reads ``mu`` of order 4, so the
    jets are seeded to that order only (every transform keeps the total order).

    A kernel called, not inlined, by the sets' kernels: compiled once for all of them (the
    chain of rules it inlines is most of what compiling a legendre set costs), for one
    call per evaluation.
    """
    n = 4 if order4 else 3
    mj, mu, xn, yn, an = position_features(m, dense, plane, a_star, z_star, n, ws)
    theta = orientation(mu, order4, ref, ws)
    return xn, yn, an, theta, normalized_legendre(mj, mu, theta, rho, sigma, ws)


@kernel
def legendre_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    rho: float,
    sigma: float,
    order4: bool,
    ref: float,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, bool]:
    """``[xn, yn, an, r1, r2, theta]`` of :class:`LegendreFeatures`.

    ``ws``: an optional :func:`legendre_workspace` every temporary and the result are taken
    from (no allocation; the result is valid until the next call with it), else new arrays.
    """
    reset(ws)
    xn, yn, an, theta, lam = legendre_core(
        m, dense, plane, a_star, z_star, rho, sigma, order4, ref, ws
    )
    r1, r2 = beta_terms(lam, ws)
    return six_rows(ws, xn, yn, an, r1, r2, theta)


#: What one :func:`legendre_features` evaluation takes: jets, tables, coefficient pairs
#: (``tests/core/test_jet.py`` checks that it is exactly this).
LEGENDRE_ROOM = (15, 6, 3)


@kernel
def legendre_workspace(order4: bool) -> Workspace:
    """The :func:`~legvs.core.jet.workspace` of :func:`legendre_features` (:data:`LEGENDRE_ROOM`),
    for jets of order 3 (4 with ``theta4``) and six features."""
    jets, tables, pairs = LEGENDRE_ROOM
    return workspace(jets, tables, pairs, 5 if order4 else 4, 6)


@dataclass(frozen=True)
class LegendrePaperFeatures(FeatureSet):
    """``s_lambda = [xn, yn, an, r1, r2, beta]`` of Tamtsia et al. 2012, taken literally.

    Attributes:
        rho: Shift factor along x (eq. 28), non-zero.
        sigma: Shift factor along y (eq. 28), non-zero.
        beta_ref: ``beta`` at the goal (set by :meth:`bind`), centres the atan2 branch.
    """

    name: ClassVar[str] = "legendre-paper"
    kernel = paper_features
    rho: float = 1.0
    sigma: float = 1.0
    beta_ref: float = bound_state(0.0)

    def __post_init__(self) -> None:
        expect(
            self.rho != 0 and self.sigma != 0,
            "options.rho/sigma",
            "non-zero shift factors",
            (self.rho, self.sigma),
        )

    def names(self) -> tuple[str, ...]:
        return ("xn", "yn", "an", "r1", "r2", "beta")

    def moment_order(self) -> int:
        return 4

    def options(self) -> dict[str, object]:
        return {"rho": self.rho, "sigma": self.sigma}

    def _resolve(self, mj: np.ndarray, dense: bool) -> FeatureSet:
        num, den = beta_terms(paper_phi(mj, centred(mj), self.rho, self.sigma))
        return dataclasses.replace(self, beta_ref=float(np.arctan2(num[0], den[0])))

    def params(self) -> tuple[object, ...]:
        return self.rho, self.sigma, self.beta_ref


@dataclass(frozen=True)
class LegendreFeatures(FeatureSet):
    """The package's Legendre set ``[xn, yn, an, r1, r2, theta]``.

    ``theta`` is the target's orientation: ``alpha`` (eq. 2, principal axis) for targets with
    an anisotropic second-order tensor, ``theta4`` (argument of ``sum (x + iy)^4`` over 4) for
    4-fold symmetric targets such as the square, whose moments of order <= 3 are all
    rotation invariant. ``r1``, ``r2`` come from the Legendre moments ``Lambda_pq`` of the
    centred coordinates expressed in the target's own frame (rotated by ``-theta``), shifted
    by ``(xs, ys)`` (eq. 28) and divided by the size ``s = sqrt((mu20 + mu02) / m00)``::

        xi + i eta = ((x - xg) + i (y - yg)) e^(-i theta) / s + (xs + i ys) / s
        r1 = Lambda21 + Lambda03,   r2 = Lambda12 + Lambda30

    (the two terms of the paper's ``beta``). They are invariant to 2-D translation, rotation
    and scale, so their ``vx, vy, vz, wz`` entries vanish at fronto-parallel poses, and the
    shift makes these odd-order moments non-zero and sensitive to ``wx, wy`` for symmetric
    targets too. See ``docs/features.md`` for the derivation and the degenerate cases.

    Attributes:
        rho: Shift factor along the target's first axis (eq. 28), non-zero.
        sigma: Shift factor along its second axis, non-zero.
        orientation: ``auto`` | ``alpha`` | ``theta4``. ``auto`` picks ``theta4`` when the
            desired second-order tensor is isotropic (relative anisotropy below
            ``symmetry_tol``), ``alpha`` otherwise.
        symmetry_tol: Relative anisotropy under which a target counts as isotropic.
        angle_ref: Orientation at the goal (set by :meth:`bind`); the angle is taken on the
            branch centred on it.
    """

    name: ClassVar[str] = "legendre"
    kernel = legendre_features
    rho: float = 0.1
    sigma: float = 0.1
    orientation: str = "auto"
    symmetry_tol: float = 1e-3
    angle_ref: float = bound_state(0.0)

    def __post_init__(self) -> None:
        expect(
            self.rho != 0 and self.sigma != 0,
            "options.rho/sigma",
            "non-zero shift factors",
            (self.rho, self.sigma),
        )
        expect(
            self.orientation in ORIENTATIONS,
            "options.orientation",
            f"one of {ORIENTATIONS}",
            self.orientation,
        )
        expect(
            self.symmetry_tol > 0, "options.symmetry_tol", "a positive tolerance", self.symmetry_tol
        )

    def names(self) -> tuple[str, ...]:
        return (
            "xn",
            "yn",
            "an",
            "r1",
            "r2",
            "alpha" if self.orientation == "auto" else self.orientation,
        )

    def moment_order(self) -> int:
        return 5

    def options(self) -> dict[str, object]:
        return {
            "rho": self.rho,
            "sigma": self.sigma,
            "orientation": self.orientation,
            "symmetry_tol": self.symmetry_tol,
        }

    def _resolve(self, mj: np.ndarray, dense: bool) -> FeatureSet:
        mu = centred(mj)
        choice = self.orientation
        if choice == "auto":
            choice = "theta4" if anisotropy(mu) < self.symmetry_tol else "alpha"
        ref = float(orientation(mu, choice == "theta4", 0.0)[0])
        return dataclasses.replace(self, orientation=choice, angle_ref=ref)

    def params(self) -> tuple[object, ...]:
        return self.rho, self.sigma, self.orientation == "theta4", self.angle_ref

    def workspace(self) -> Workspace | None:
        # single evaluations take one too, as the batched loop does: one compiled overload
        # serves both (numba compiles one per argument types; this kernel is the costliest)
        return _workspace(self.orientation == "theta4")


_THREAD = threading.local()


def _workspace(order4: bool) -> Workspace:
    """This thread's :func:`legendre_workspace` (one per thread: a kernel running as Python
    can be interrupted by another thread's evaluation)."""
    cache = _THREAD.__dict__.setdefault("workspaces", {})
    if order4 not in cache:
        cache[order4] = legendre_workspace(order4)
    return cache[order4]
