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

from legvs.core.jet import Workspace, div, mul, power
from legvs.core.kernel import kernel
from legvs.errors import DegenerateError, expect
from legvs.features.base import (
    FeatureSet,
    anisotropy,
    bound_state,
    centred,
    orientation_alpha,
    position_features,
    six_rows,
)

Invariants = Literal["auto", "pxpy", "sxsy", "points5"]
INVARIANTS: tuple[str, ...] = ("auto", "pxpy", "sxsy", "points5")
_NAMES = {"pxpy": ("Px", "Py"), "sxsy": ("sx", "sy"), "points5": ("r1", "r2")}


@kernel
def _third_along(mu: np.ndarray, alpha: float) -> float:
    """Third-order moment along the axis at angle ``alpha`` (decides the +-pi ambiguity)."""
    c, s = np.cos(alpha), np.sin(alpha)
    return (
        c**3 * mu[3, 0, 0]
        + 3 * c * c * s * mu[2, 1, 0]
        + 3 * c * s * s * mu[1, 2, 0]
        + s**3 * mu[0, 3, 0]
    )


@kernel
def _modulus2(re: np.ndarray, im: np.ndarray) -> np.ndarray:
    """``re^2 + im^2``."""
    return mul(re, re) + mul(im, im)


@kernel
def invariant_pair(mu: np.ndarray, m00: np.ndarray, which: str) -> tuple[np.ndarray, np.ndarray]:
    """The two rotation/scale invariants of :data:`INVARIANTS` from centred moments."""
    if which == "points5":
        in1 = _modulus2(mu[5, 0] + 2 * mu[3, 2] + mu[1, 4], mu[0, 5] + 2 * mu[2, 3] + mu[4, 1])
        in2 = _modulus2(
            mu[5, 0] - 2 * mu[3, 2] - 3 * mu[1, 4], mu[0, 5] - 2 * mu[2, 3] - 3 * mu[4, 1]
        )
        in3 = _modulus2(
            mu[5, 0] - 10 * mu[3, 2] + 5 * mu[1, 4], mu[0, 5] - 10 * mu[2, 3] + 5 * mu[4, 1]
        )
        return div(in1, in3), div(in2, in3)
    c1 = mu[2, 0] - mu[0, 2]
    s1 = 2.0 * mu[1, 1]
    c2 = mu[0, 3] - 3.0 * mu[2, 1]
    s2 = mu[3, 0] - 3.0 * mu[1, 2]
    h1 = _modulus2(c1, s1)
    h3 = mu[2, 0] + mu[0, 2]
    if which == "pxpy":
        return div(h1, mul(h3, h3)), div(mul(m00, _modulus2(c2, s2)), power(h3, 3.0))
    c3 = mul(c1, c1) - mul(s1, s1)
    s3 = 2.0 * mul(s1, c1)
    k = div(mul(h1, power(h3, 1.5)), power(m00, 0.5))
    return div(mul(c2, c3) + mul(s2, s3), k), div(mul(s2, c3) - mul(c2, s3), k)


@kernel
def disambiguated_alpha(mu: np.ndarray, alpha_ref: float) -> np.ndarray:
    """``alpha`` on the full turn: ``+pi`` when the third moment along the axis is negative.

    For (nearly) centrally symmetric targets that moment vanishes and its sign is noise;
    then the half-turn closest to ``alpha_ref`` is kept instead (``nan``: no reference yet).
    """
    if not anisotropy(mu) > 1e-9:  # nan (a zero-size target) counts as isotropic
        raise DegenerateError(
            "feature 'alpha' is undefined: the second-order tensor is isotropic "
            "(e.g. a square or a disc); use the legendre set's theta4"
        )
    alpha = orientation_alpha(mu, 0.0)
    t = _third_along(mu, alpha[0])
    scale = abs(mu[2, 0, 0] + mu[0, 2, 0]) ** 1.5 / max(mu[0, 0, 0], 1e-300) ** 0.5
    out = alpha.copy()
    if abs(t) > 1e-3 * scale or np.isnan(alpha_ref):
        if t < 0:
            out[0] += np.pi
    else:
        out[0] += np.pi * np.round((alpha_ref - alpha[0]) / np.pi)
    return out


@kernel
def geometric_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    which: str,
    alpha_ref: float,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, bool]:
    """``[xn, yn, an, i1, i2, alpha]`` of :class:`GeometricFeatures` (``ws`` unused: the
    temporaries are new arrays)."""
    mj, mu, xn, yn, an = position_features(m, dense, plane, a_star, z_star)
    i1, i2 = invariant_pair(mu, mj[0, 0], which)
    return six_rows(None, xn, yn, an, i1, i2, disambiguated_alpha(mu, alpha_ref))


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
    kernel = geometric_features
    invariants: str = "auto"
    alpha_ref: float | None = bound_state()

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

    def _resolve(self, mj: np.ndarray, dense: bool) -> FeatureSet:
        inv = self.invariants
        if inv == "auto":
            inv = "pxpy" if dense else "points5"
        alpha = float(disambiguated_alpha(centred(mj), 0.0)[0])
        return dataclasses.replace(self, invariants=inv, alpha_ref=alpha)

    def params(self) -> tuple[object, ...]:
        return self.invariants, np.nan if self.alpha_ref is None else self.alpha_ref
