"""The classical geometric-moment set ``[xn, yn, an, i1, i2, alpha]``.

``xn, yn, an`` (Tahri & Chaumette 2005) control the translations; two invariants to 2-D
translation, rotation and scale control ``wx, wy``; ``alpha`` (principal-axis angle,
Chaumette 2004) controls ``wz``. Invariant pairs (option ``invariants``), with
``c1 = mu20 - mu02``, ``s1 = 2 mu11``, ``c2 = mu03 - 3 mu21``, ``s2 = mu30 - 3 mu12``,
``c3 = c1^2 - s1^2``, ``s3 = 2 s1 c1``, ``H1 = c1^2 + s1^2``, ``H2 = c2^2 + s2^2``,
``H3 = mu20 + mu02``:

- ``pxpy`` (Tahri & Chaumette 2005, non-symmetric objects): ``Px = H1 / H3^2``,
  ``Py = m00 H2 / H3^3``.
- ``sxsy`` (centrally symmetric objects, as transcribed in Tamtsia et al. 2012 from
  Chaumette 2004 / Tahri & Chaumette 2005): ``sx = (c2 c3 + s2 s3) / K``,
  ``sy = (s2 c3 - c2 s3) / K``, ``K = H1 H3^(3/2) / sqrt(m00)``. Measured: with these
  definitions ``sx + i sy = (c2 + i s2) conj(c3 + i s3) / K`` has phase ``e^(-i theta)``
  under an image rotation ``theta``, so the pair is invariant to translation and scale but
  *not* to rotation (its ``wz`` entries are non-zero); kept as written, see
  ``docs/features.md``.
- ``points5`` (the point-set choice of Tahri & Chaumette 2005: order-5 moments, whose
  interaction matrix is better conditioned for a few points): with the complex moments
  ``c_pq = sum z^p conj(z)^q``, ``In1 = |c32|^2``, ``In2 = |c41|^2``, ``In3 = |c50|^2``,
  ``r1 = In1 / In3``, ``r2 = In2 / In3``.

``m00`` (not the area ``a``) makes ``Py`` and ``K`` scale invariant for point sets and regions
alike. Degenerate cases: ``alpha`` is undefined for an isotropic second-order tensor
(``H1 = 0``, e.g. the square of four points); ``sxsy`` needs ``H1 != 0``; ``pxpy``'s ``Py`` has
zero gradient wherever ``c2 = s2 = 0`` (centrally symmetric targets at the goal); ``points5``
is undefined when ``c50 = 0`` (the square). These show as a rank-deficient ``L*``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from legvs.errors import DegenerateError, expect
from legvs.features.base import FeatureSet, centred, normalized_position, orientation_alpha
from legvs.features.jet import Jet

Invariants = Literal["auto", "pxpy", "sxsy", "points5"]
INVARIANTS: tuple[str, ...] = ("auto", "pxpy", "sxsy", "points5")
_NAMES = {"pxpy": ("Px", "Py"), "sxsy": ("sx", "sy"), "points5": ("r1", "r2")}


def _third_along(mu: Jet, alpha: float) -> float:
    """Third-order moment along the axis at angle ``alpha`` (decides the +-pi ambiguity)."""
    c, s = np.cos(alpha), np.sin(alpha)
    v = mu.v
    return float(
        c**3 * v[3, 0] + 3 * c * c * s * v[2, 1] + 3 * c * s * s * v[1, 2] + s**3 * v[0, 3]
    )


def invariant_pair(mu: Jet, m00: Jet, which: str) -> tuple[Jet, Jet]:
    """The two rotation/scale invariants of :data:`INVARIANTS` from centred moments."""
    if which == "points5":

        def sq(re: Jet, im: Jet) -> Jet:
            return re * re + im * im

        in1 = sq(mu[5, 0] + 2 * mu[3, 2] + mu[1, 4], mu[0, 5] + 2 * mu[2, 3] + mu[4, 1])
        in2 = sq(mu[5, 0] - 2 * mu[3, 2] - 3 * mu[1, 4], mu[0, 5] - 2 * mu[2, 3] - 3 * mu[4, 1])
        in3 = sq(mu[5, 0] - 10 * mu[3, 2] + 5 * mu[1, 4], mu[0, 5] - 10 * mu[2, 3] + 5 * mu[4, 1])
        return in1 / in3, in2 / in3
    c1 = mu[2, 0] - mu[0, 2]
    s1 = 2.0 * mu[1, 1]
    c2 = mu[0, 3] - 3.0 * mu[2, 1]
    s2 = mu[3, 0] - 3.0 * mu[1, 2]
    h1 = c1 * c1 + s1 * s1
    h3 = mu[2, 0] + mu[0, 2]
    if which == "pxpy":
        h2 = c2 * c2 + s2 * s2
        return h1 / (h3 * h3), m00 * h2 / (h3 * h3 * h3)
    c3 = c1 * c1 - s1 * s1
    s3 = 2.0 * s1 * c1
    k = h1 * h3**1.5 / m00**0.5
    return (c2 * c3 + s2 * s3) / k, (s2 * c3 - c2 * s3) / k


@dataclass(frozen=True)
class GeometricFeatures(FeatureSet):
    """``s_m = [xn, yn, an, i1, i2, alpha]`` from geometric moments.

    Attributes:
        invariants: ``pxpy`` | ``sxsy`` | ``points5`` | ``auto`` (``points5`` for point sets,
            ``pxpy`` for regions, as in Tahri & Chaumette 2005).
        alpha_ref: Principal-axis angle of the desired image after the +-pi choice (set by
            :meth:`bind`): alpha is taken in the half-turn closest to it.
    """

    name: ClassVar[str] = "geometric"
    invariants: str = "auto"
    alpha_ref: float | None = None

    def __post_init__(self) -> None:
        expect(
            self.invariants in INVARIANTS,
            "options.invariants",
            f"one of {INVARIANTS}",
            self.invariants,
        )

    def names(self) -> tuple[str, ...]:
        return ("xn", "yn", "an", *_NAMES.get(self.invariants, ("i1", "i2")), "alpha")

    def moment_order(self) -> int:
        return 6 if self.invariants in ("points5", "auto") else 4

    def options(self) -> dict[str, object]:
        return {"invariants": self.invariants}

    def _resolve(self, mj: Jet, kind: str) -> FeatureSet:
        inv = self.invariants
        if inv == "auto":
            inv = "points5" if kind == "points" else "pxpy"
        mu = centred(mj)
        alpha = float(disambiguated_alpha(mu, 0.0).v)
        return dataclasses.replace(self, invariants=inv, alpha_ref=alpha)

    def _features(self, mj: Jet, kind: str, a_star: float, z_star: float) -> list[Jet]:
        mu = centred(mj)
        xn, yn, an = normalized_position(mj, mu, kind, a_star, z_star)
        i1, i2 = invariant_pair(mu, mj[0, 0], self.invariants)
        return [xn, yn, an, i1, i2, disambiguated_alpha(mu, self.alpha_ref)]


def disambiguated_alpha(mu: Jet, alpha_ref: float | None) -> Jet:
    """``alpha`` on the full turn: ``+pi`` when the third moment along the axis is negative.

    For (nearly) centrally symmetric targets that moment vanishes and its sign is noise;
    then the half-turn closest to ``alpha_ref`` is kept instead.
    """
    v = mu.v
    if np.hypot(v[2, 0] - v[0, 2], 2 * v[1, 1]) <= 1e-9 * abs(v[2, 0] + v[0, 2]):
        raise DegenerateError(
            "feature 'alpha' is undefined: the second-order tensor is isotropic "
            "(e.g. a square or a disc); use the legendre set's theta4"
        )
    alpha = orientation_alpha(mu)
    t = _third_along(mu, float(alpha.v))
    scale = float(mu.v[2, 0] + mu.v[0, 2]) ** 1.5 / max(float(mu.v[0, 0]), 1e-300) ** 0.5
    if abs(t) > 1e-3 * abs(scale) or alpha_ref is None:
        return alpha + np.pi if t < 0 else alpha
    return alpha + np.pi * np.round((alpha_ref - float(alpha.v)) / np.pi)
