"""``legendre-redundant``: the legendre set plus Legendre moments that break its aliasing.

Six features of a four-point target do not determine the camera pose uniquely: from about
2 % of the starts within +-(0.12, 0.12, 0.2) m, +-(20, 20, 40) deg of the quadrilateral,
the ``legendre`` set's servo stops where ``s = s*`` exactly, 0.1-0.35 m from the goal (a
*false equilibrium*, docs/statuses.md). There the two sums ``r1 = Lambda21 + Lambda03`` and
``r2 = Lambda12 + Lambda30`` agree with the goal while the moments themselves do not (at the
start of ``tests/features/test_redundant.py``: ``Lambda30`` 4.19 vs 4.17, ``Lambda12``
-0.362 vs -0.342, ``Lambda04`` 0.26 vs 0.12): the image differs by up to 13 px. Adding the
complementary combinations ``r3 = Lambda12 - Lambda30`` and ``r4 = Lambda21 - Lambda03``
(and, with ``extra=3``, ``r5 = Lambda20 - Lambda02``, the anisotropy in the target's own
frame) makes ``s`` an (almost) injective function of the pose; the servo law solves the
``(k, 6)`` system by least squares (``L^+``), so with ``k > 6`` features the error cannot
vanish at those poses.

The extra features come from the same normalized Legendre moments ``Lambda_pq`` as
``r1, r2`` (translation, rotation and scale invariant, see :mod:`legvs.features.legendre`),
so their ``vx, vy, vz, wz`` entries vanish at fronto-parallel poses too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from legvs.core.jet import Workspace, reset
from legvs.core.kernel import kernel
from legvs.errors import expect
from legvs.features.base import finite_rows
from legvs.features.legendre import (
    LegendreFeatures,
    beta_terms,
    legendre_core,
    legendre_workspace,
)


@kernel
def redundant_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    rho: float,
    sigma: float,
    order4: bool,
    ref: float,
    extra: int,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, bool]:
    """``[xn, yn, an, r1, r2, theta, r3, r4(, r5)]`` of :class:`LegendreRedundantFeatures`.

    The legendre set's own :func:`~legvs.features.legendre.legendre_core` (one compiled
    kernel for both sets) in its :func:`~legvs.features.legendre.legendre_workspace` ``ws``
    (a new one when None), the extra rows computed from it.
    """
    if ws is None:
        return _redundant_rows(
            m, dense, plane, a_star, z_star, rho, sigma, order4, ref, extra,
            legendre_workspace(order4),
        )  # fmt: skip
    return _redundant_rows(m, dense, plane, a_star, z_star, rho, sigma, order4, ref, extra, ws)


@kernel
def _redundant_rows(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    rho: float,
    sigma: float,
    order4: bool,
    ref: float,
    extra: int,
    ws: Workspace,
) -> tuple[np.ndarray, bool]:
    """:func:`redundant_features` in the workspace ``ws`` (new rows: they outlive it)."""
    reset(ws)
    xn, yn, an, theta, lam = legendre_core(
        m, dense, plane, a_star, z_star, rho, sigma, order4, ref, ws
    )
    r1, r2 = beta_terms(lam)
    r3 = lam[1, 2] - lam[3, 0]
    r4 = lam[2, 1] - lam[0, 3]
    if extra >= 3:
        r5 = lam[2, 0] - lam[0, 2]
        return finite_rows(np.vstack((xn, yn, an, r1, r2, theta, r3, r4, r5)))
    return finite_rows(np.vstack((xn, yn, an, r1, r2, theta, r3, r4)))


@dataclass(frozen=True)
class LegendreRedundantFeatures(LegendreFeatures):
    """``legendre`` + ``extra`` features: ``r3 = Lambda12 - Lambda30``, ``r4 = Lambda21 -
    Lambda03`` (``extra = 2``), and ``r5 = Lambda20 - Lambda02`` (``extra = 3``).

    Attributes:
        extra: 2 or 3 extra features (8 or 9 in all).
    """

    name: ClassVar[str] = "legendre-redundant"
    kernel = redundant_features
    extra: int = 2

    def __post_init__(self) -> None:
        super().__post_init__()
        expect(self.extra in (2, 3), "options.extra", "2 or 3", self.extra)

    def names(self) -> tuple[str, ...]:
        return (*super().names(), "r3", "r4", "r5")[: 6 + self.extra]

    def angles(self) -> tuple[bool, ...]:
        return tuple(i == 5 for i in range(6 + self.extra))

    def options(self) -> dict[str, object]:
        return {**super().options(), "extra": self.extra}

    def params(self) -> tuple[object, ...]:
        return (*super().params(), self.extra)
