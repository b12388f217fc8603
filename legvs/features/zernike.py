"""``zernike``: ``[xn, yn, an, z33r, z33i, theta]`` from Zernike moments of the normalized target.

Zernike moments (Teague 1980; Khotanzad & Hong 1990) are the classical orthogonal moments
on the unit disk: ``Z_nm = (n + 1)/pi <V*_nm>`` with ``V_nm(rho, phi) = R_nm(rho) e^(i m
phi)``, ``n - |m|`` even, and ``<.>`` the mean over the target (its points, or its region
per unit area). Each is a fixed linear combination of complex moments ``<zbar^a z^b>``, hence
of geometric moments, so its interaction matrix follows from ``L_m`` by the chain rule
(``docs/derivations.md`` §9). Under a rotation of the image by ``phi0`` a moment turns by
``e^(-i m phi0)``: the argument of ``Z_nm`` is an orientation and ``Z_nm e^(i m theta)`` with
``theta`` the target's own orientation is rotation invariant.

The set takes the moments of the *normalized* target: centred on its centroid, expressed in
its own frame (turned by ``-theta``) and divided by its size ``s = sqrt((mu20 + mu02) /
m00)``, ``zeta = ((x - xg) + i (y - yg)) e^(-i theta) / s``:

- ``xn, yn, an`` (Tahri & Chaumette 2005, as every set) control the translations;
- ``theta = -arg(Z22) / 2``, the principal-axis angle ``alpha`` (``Z22`` is ``3/pi
  <zbar^2>``), or ``theta4 = -arg(Z44) / 4`` for 4-fold symmetric targets (the square),
  whose second-order moments are isotropic: it controls ``wz``;
- ``z33r + i z33i = Z33 = 4/pi <zbar^3>`` of the normalized target: invariant to 2-D
  translation, rotation and scale, so their ``vx, vy, vz, wz`` entries vanish at
  fronto-parallel poses, and linear in the third-order moments, which a tilt changes at first
  order even where they vanish (symmetric targets at the goal): they control ``wx, wy``.

Of the third-order pairs (``Z31``, ``Z33``, and their mixed real and imaginary parts), ``Z33``
gives the best-conditioned ``L*`` at every goal measured (``docs/features.md``: 11 for the
quadrilateral's four points, 2.5 for the square's, 3.5 for the region of
``scenarios/region.yaml``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from legvs.core.jet import Workspace, div, lincomb, new_jet, scale, sqrt
from legvs.core.kernel import inline_kernel, kernel
from legvs.errors import expect
from legvs.features.base import (
    FeatureSet,
    anisotropy,
    bound_state,
    centred,
    position_features,
    six_rows,
)
from legvs.features.legendre import ORIENTATIONS, orientation
from legvs.moments.transforms import rotated, scaled

#: ``4 / pi``: the factor ``(n + 1) / pi`` of ``Z33``.
_K33 = 4.0 / math.pi


@inline_kernel
def normalized_moments(mj: np.ndarray, mu: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Means ``<xi^p eta^q>`` of the normalized target ``xi + i eta = zeta`` (module
    docstring): the centred moments ``mu`` turned by ``-theta``, divided by ``m00 s^(p+q)``."""
    m00 = mj[0, 0]
    s = lincomb(1.0, mu[2, 0], 1.0, mu[0, 2], new_jet(None, m00))
    sqrt(div(s, m00, s), s)  # in place: s = sqrt((mu20 + mu02) / m00)
    return scaled(rotated(mu, theta), s, s, m00)


@inline_kernel
def zernike33(eta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Z33 = 4/pi <zbar^3>`` of the normalized moments ``eta``: ``(Re, Im) = 4/pi
    (eta30 - 3 eta12, eta03 - 3 eta21)``."""
    re = lincomb(1.0, eta[3, 0], -3.0, eta[1, 2], new_jet(None, eta[0, 0]))
    im = lincomb(1.0, eta[0, 3], -3.0, eta[2, 1], new_jet(None, eta[0, 0]))
    return scale(_K33, re, re), scale(_K33, im, im)


@kernel
def zernike_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    order4: bool,
    ref: float,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, bool]:
    """``[xn, yn, an, z33r, z33i, theta]`` of :class:`ZernikeFeatures` (``ws`` unused: the
    temporaries are new arrays).

    The jets are seeded to order 3 (``Z33`` and ``alpha``), or 4 for ``theta4``.
    """
    mj, mu, xn, yn, an = position_features(m, dense, plane, a_star, z_star, 4 if order4 else 3)
    theta = orientation(mu, order4, ref)
    z33r, z33i = zernike33(normalized_moments(mj, mu, theta))
    return six_rows(None, xn, yn, an, z33r, z33i, theta)


@dataclass(frozen=True)
class ZernikeFeatures(FeatureSet):
    """``s = [xn, yn, an, z33r, z33i, theta]`` from Zernike moments (module docstring).

    Attributes:
        orientation: ``auto`` | ``alpha`` | ``theta4``: ``-arg(Z22)/2`` or ``-arg(Z44)/4``.
            ``auto`` picks ``theta4`` when the desired second-order tensor is isotropic
            (relative anisotropy below ``symmetry_tol``), ``alpha`` otherwise.
        symmetry_tol: Relative anisotropy under which a target counts as isotropic.
        angle_ref: Orientation at the goal (set by :meth:`bind`); the angle is taken on the
            branch centred on it.
    """

    name: ClassVar[str] = "zernike"
    kernel = zernike_features
    orientation: str = "auto"
    symmetry_tol: float = 1e-3
    angle_ref: float = bound_state(0.0)

    def __post_init__(self) -> None:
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
        theta = "alpha" if self.orientation == "auto" else self.orientation
        return ("xn", "yn", "an", "z33r", "z33i", theta)

    def moment_order(self) -> int:
        return 5  # theta4 reads moments of order 4, whose L_m needs order 5

    def params(self) -> tuple[object, ...]:
        return self.orientation == "theta4", self.angle_ref

    def _resolve(self, mj: np.ndarray, dense: bool) -> FeatureSet:
        mu = centred(mj)
        choice = self.orientation
        if choice == "auto":
            choice = "theta4" if anisotropy(mu) < self.symmetry_tol else "alpha"
        ref = float(orientation(mu, choice == "theta4", 0.0)[0])
        return dataclasses.replace(self, orientation=choice, angle_ref=ref)
