"""Direct servoing on discrete orthogonal moments: Tchebichef moments of the weighted frame.

Chen, Meng & Liu 2023 ("Direct visual servoing based on discrete orthogonal moments") take
the discrete orthogonal moments of the image themselves as the features. Here they are the
Tchebichef moments of the border-weighted frame ``w I`` (so content entering the view
enters continuously):

    T_pq = sum_uv t_p(u) t_q(v) w(u, v) I(u, v),        p + q <= n,

with ``t_p`` the orthonormal discrete Tchebichef polynomials on the image's ``W`` columns
(``t_q``: its ``H`` rows), i.e. the polynomials orthonormal for the uniform measure on
``0 .. W - 1`` (obtained here by a QR factorization of the Vandermonde matrix of a centred
variable, well conditioned). Each ``t_p`` is a polynomial of degree ``p`` in ``u = px x + u0``,
so ``T = C_x m C_y^T`` is linear in the weighted geometric moments ``m`` of orders ``<= n``
(:mod:`legvs.moments.photometric`), and ``L_T = C_x L_m C_y^T`` is exact. The features are
``T_pq / T_00*`` (a constant scale set at the goal).

With ``normalize``, the moments of the frame's deviation from its weighted mean, scaled to
unit norm: ``v = T - mu T^1`` (``p + q >= 1``), ``mu = T_00 / T^1_00`` the weighted mean
intensity, ``T^1`` the moments of the weight alone (a constant frame: ``L = 0``), and
``s = v / |v|``, ``L_s = (I - s s^T) L_v / |v|``. A lighting change ``I' = a I + b``
(``a > 0``) gives ``v' = a v``, so ``s`` is exactly invariant to it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from legvs.errors import DegenerateError, InputError, expect
from legvs.features.base import FeatureSet, FeatureValue, FrameFeatureSet, bound_state
from legvs.features.moment_jet import moment_jet
from legvs.moments.geometric import Moments
from legvs.moments.photometric import PhotometricMoments, weighted_moments


def tchebichef_basis(N: int, n: int) -> np.ndarray:
    """``(n + 1, n + 1)`` coefficients ``c[p, i]`` of the orthonormal discrete Tchebichef
    polynomials on ``u = 0 .. N - 1`` in the centred variable ``t = (2u - N + 1) / N``:
    ``t_p(u) = sum_i c[p, i] t^i`` (leading coefficient positive)."""
    expect(N > n, "options.order", f"an order below the image size {N}", n)
    t = (2.0 * np.arange(N) - N + 1) / N
    V = t[:, None] ** np.arange(n + 1)
    _, R = np.linalg.qr(V)
    C = np.linalg.inv(R).T  # t_p = V R^-1 column p
    return C * np.sign(np.diag(C))[:, None]


def normalized_basis(N: int, n: int, f: float, c: float) -> np.ndarray:
    """Coefficients in the normalized coordinate ``x = (u - c) / f``: ``t_p = sum_j B[p, j]
    x^j``, from ``t = a x + b`` with ``a = 2 f / N``, ``b = (2 c - N + 1) / N``."""
    C = tchebichef_basis(N, n)
    a, b = 2.0 * f / N, (2.0 * c - N + 1) / N
    # (a x + b)^i = sum_j binom(i, j) a^j b^(i - j) x^j
    P = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for j in range(i + 1):
            P[i, j] = math.comb(i, j) * a**j * b ** (i - j)
    return C @ P


@dataclass(frozen=True)
class TchebichefFeatures(FrameFeatureSet):
    """Tchebichef moments ``T_pq / T_00*`` of the weighted frame, ``p + q <= order``.

    Attributes:
        order: Highest total order ``n`` (``(n + 1)(n + 2) / 2`` features), 1..8.
        normalize: Zero-mean, unit-norm moments (invariant to a gain and offset of the
            intensities, module docstring); ``T_00`` is then left out.
        scale: ``T_00`` at the goal (set by :meth:`bind`).
        basis: ``(B_x, B_y)`` polynomial coefficients in normalized coordinates (set by
            :meth:`bind` from the desired frame's camera).
    """

    name: ClassVar[str] = "tchebichef"
    order: int = 3
    normalize: bool = False
    scale: float = bound_state(1.0)
    basis: tuple[np.ndarray, np.ndarray] | None = dataclasses.field(
        default=None, metadata={"bound": True}, compare=False
    )
    ones: np.ndarray | None = dataclasses.field(
        default=None, metadata={"bound": True}, compare=False
    )

    def __post_init__(self) -> None:
        expect(
            isinstance(self.order, int) and 1 <= self.order <= 8,
            "options.order",
            "an integer in 1..8",
            self.order,
        )

    def names(self) -> tuple[str, ...]:
        n = self.order
        names = tuple(f"T{p}{k - p}" for k in range(n + 1) for p in range(k, -1, -1))
        return names[1:] if self.normalize else names

    def moment_order(self) -> int:
        return self.order + 1  # the jets of order n come from a table of order n + 1

    def angles(self) -> tuple[bool, ...]:
        return (False,) * len(self.names())

    def options(self) -> dict[str, object]:
        return {"order": self.order, "normalize": self.normalize}

    def _moments(self, moments: Moments, plane: npt.ArrayLike, basis: tuple) -> np.ndarray:
        """``(k, 7)`` jets of ``T_pq`` (unscaled), in :meth:`names` order."""
        n1 = self.order + 1
        J = moment_jet(moments, plane)[:n1, :n1]  # orders <= n (the table may hold more)
        Bx, By = basis
        T = np.einsum("pj,jlc,ql->pqc", Bx, J, By)
        n = self.order
        return np.array([T[p, k - p] for k in range(n + 1) for p in range(k, -1, -1)])

    def bind_view(self, view: PhotometricMoments, z_star: float) -> FeatureSet:
        """Fix the polynomial basis (the desired frame's camera) and ``T_00*``."""
        intr, n = view.intrinsics, self.order
        basis = (
            normalized_basis(intr.width, n, intr.px, intr.u0),  # type: ignore[union-attr]
            normalized_basis(intr.height, n, intr.py, intr.v0),  # type: ignore[union-attr]
        )
        T00 = float(self._moments(view, (0.0, 0.0, 1.0), basis)[0, 0])
        if not (math.isfinite(T00) and T00 > 0):
            raise InputError(f"feature set 'tchebichef': expected a textured goal, got T00 = {T00}")
        flat = weighted_moments(np.ones(view.frame.shape), intr, n + 1, view.weight)  # type: ignore[arg-type, union-attr]
        ones = self._moments(flat, (0.0, 0.0, 1.0), basis)[:, 0]
        bound = dataclasses.replace(
            self, z_star=float(z_star), a_star=1.0, scale=T00, basis=basis, ones=ones
        )
        if self.normalize:
            v = self._moments(view, (0.0, 0.0, 1.0), basis)[:, 0]
            dev = v[1:] - ones[1:] * v[0] / ones[0]
            if not np.linalg.norm(dev) > 1e-12 * abs(v[0]):
                raise InputError("feature set 'tchebichef': expected a textured goal, got a "
                                 "uniform one (no deviation from its mean)")  # fmt: skip
        return bound

    def evaluate_view(self, view: PhotometricMoments, plane: npt.ArrayLike) -> FeatureValue:
        """``s = T / T_00*`` and ``L_s = C_x L_m C_y^T / T_00*`` (module docstring)."""
        if self.basis is None:
            raise InputError("feature set 'tchebichef': call bind(desired, z_star) first")
        jets = self._moments(view, plane, self.basis)
        names, angles = self._layout
        if not self.normalize:
            jets = jets / self.scale
            return FeatureValue(names, jets[:, 0].copy(), jets[:, 1:].copy(), angles)
        ones = self.ones
        mu = jets[0] / ones[0]  # type: ignore[index]  # the weighted mean, as a jet
        v = jets[1:] - ones[1:, None] * mu[None, :]  # type: ignore[index]
        norm = float(np.linalg.norm(v[:, 0]))
        if not norm > 0:
            raise DegenerateError("feature set 'tchebichef': a uniform view (no deviation)")
        s = v[:, 0] / norm
        L = (v[:, 1:] - np.outer(s, s @ v[:, 1:])) / norm
        return FeatureValue(names, s, L, angles)
