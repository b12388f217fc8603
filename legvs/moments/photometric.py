"""Photometric moments with a border weight, and their exact interaction matrix.

For a frame ``I(x, y)`` (here the darkness ``1 - g / 255`` of the grey level ``g``) and a
spatial weight ``w(x, y)`` that vanishes on the image border,

    m_pq = ∬ w(x, y) I(x, y) x^p y^q dx dy                    (normalized coordinates)

(Bakthavatchalam, Chaumette & Tahri, ICRA 2015 and T-RO 2018). Under brightness constancy
``dI/dt = -∇I · ẋ`` with ``ẋ = L_x v``, and integration by parts over the image (the
boundary term carries ``w`` and vanishes):

    dm_pq/dt = ∬ I [∇f · ẋ + f div ẋ] dx dy,        f = w x^p y^q,

which is linear in ``v`` and, on the plane ``1/Z = A x + B y + C``, linear in ``(A, B, C)``.
Expanding ``∇f = (w_x x^p y^q + p w x^(p-1) y^q, w_y x^p y^q + q w x^p y^(q-1))`` gives
``L_m`` from three moment tables of the frame, weighted by ``w``, ``∂w/∂x`` and ``∂w/∂y``,
two orders higher than ``m`` (``docs/derivations.md``, "Weighted photometric moments").
Content entering or leaving the view is weighted down to zero first, so the moments move
continuously and ``L_m`` stays exact when the scene overflows the view.

The weight is a flat-top window, separable, ``w = h(u) h(v)``: zero within ``inset`` pixels
of the border, rising to 1 with the quintic smootherstep ``S(t) = 6 t^5 - 15 t^4 + 10 t^3``
(``w`` and its first two derivatives continuous) over a band of ``band`` times the distance
from the inset to the centre of the image's smaller side, 1 in the interior, so the
interior content weighs equally (``band = 1``: a bump that reaches 1 at the centre only).
The band is a fraction of the view, so a scenario behaves alike at any resolution.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError, expect
from legvs.moments.geometric import Moments, triangle_mask


@dataclass(frozen=True)
class BorderWeight:
    """The flat-top border weight ``w = h(u) h(v)`` (module docstring).

    Attributes:
        band: Width of the rising band, as a fraction of the distance from the inset to the
            centre of the image's smaller side, in ``(0, 1]`` (1: no flat interior).
        inset: Pixels along the border where ``w = 0`` [pixel], >= 0.
    """

    band: float = 0.75
    inset: float = 2.0

    def __post_init__(self) -> None:
        expect(0 < self.band <= 1, "target.weight.band", "a fraction in (0, 1]", self.band)
        expect(self.inset >= 0, "target.weight.inset", "an inset >= 0 px", self.inset)

    def band_px(self, width: int, height: int) -> float:
        """The band [pixel] in a ``width x height`` image."""
        return self.band * (min(width, height) / 2 - self.inset)

    def check(self, width: int, height: int) -> None:
        """Refuse a weight that leaves no flat interior in a ``width x height`` image.

        Raises:
            InputError: naming ``target.weight.band`` and the largest band that fits.
        """
        half = min(width, height) / 2
        if self.inset >= half - 1.0:
            raise InputError(
                f"target.weight.inset: expected an inset below {half - 1.0:g} px for a "
                f"{width}x{height} camera (the weight would leave no pixel with weight), "
                f"got {self.inset:g}"
            )

    def profile(self, n: int, band_px: float) -> tuple[np.ndarray, np.ndarray]:
        """``(h, dh/du)`` along ``n`` pixels (centres at ``0 .. n - 1``) [1/pixel], for a
        band of ``band_px`` pixels (:meth:`band_px`)."""
        i = np.arange(n, dtype=float)
        left = i + 0.5 <= n - 0.5 - i
        d = np.where(left, i + 0.5, n - 0.5 - i)  # distance from the centre to the edge
        t = np.clip((d - self.inset) / band_px, 0.0, 1.0)
        h = t**3 * (10.0 + t * (-15.0 + 6.0 * t))
        dh = 30.0 * t**2 * (1.0 - t) ** 2 / band_px
        return h, np.where(left, dh, -dh)

    def image(self, width: int, height: int) -> np.ndarray:
        """``(height, width)`` weight of each pixel (read-only, computed once per size)."""
        return _weight_image(self, width, height)

    def support(self, width: int, height: int) -> np.ndarray:
        """``(height, width)`` mask of the pixels that weigh (read-only, computed once)."""
        return _support(self, width, height)


@functools.lru_cache(maxsize=16)
def _weight_image(weight: BorderWeight, width: int, height: int) -> np.ndarray:
    b = weight.band_px(width, height)
    hu, _ = weight.profile(width, b)
    hv, _ = weight.profile(height, b)
    w = hv[:, None] * hu[None, :]
    w.flags.writeable = False
    return w


@functools.lru_cache(maxsize=16)
def _support(weight: BorderWeight, width: int, height: int) -> np.ndarray:
    mask = _weight_image(weight, width, height) > 0
    mask.flags.writeable = False
    return mask


@functools.lru_cache(maxsize=16)
def _tables(
    weight: BorderWeight, intrinsics: Intrinsics, order: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The per-column and per-row factors of :func:`weighted_moments` (computed once per
    weight, camera and order): ``(W, 2 (n + 3))`` ``[x^i h(u), x^i px h'(u)]``, and
    ``(H, n + 3)`` ``y^j h(v) dA`` and ``y^j py h'(v) dA``."""
    W, H = intrinsics.width, intrinsics.height
    n3 = order + 3
    band = weight.band_px(W, H)
    hu, dhu = weight.profile(W, band)
    hv, dhv = weight.profile(H, band)
    x = (np.arange(W) - intrinsics.u0) / intrinsics.px
    y = (np.arange(H) - intrinsics.v0) / intrinsics.py
    X = x[:, None] ** np.arange(n3)
    Y = y[:, None] ** np.arange(n3)
    dA = 1.0 / (intrinsics.px * intrinsics.py)
    cols = np.ascontiguousarray(
        np.concatenate([X * hu[:, None], X * (dhu * intrinsics.px)[:, None]], axis=1)
    )
    Yw = np.ascontiguousarray((Y * (hv * dA)[:, None]).T)
    Yd = np.ascontiguousarray((Y * (dhv * intrinsics.py * dA)[:, None]).T)
    for a in (cols, Yw, Yd):
        a.flags.writeable = False
    return cols, Yw, Yd


@dataclass(frozen=True)
class PhotometricMoments(Moments):
    """Weighted photometric moments of a frame, with what their interaction matrix needs.

    Attributes:
        parts: ``(4, n + 1, n + 1, 6)``: ``L_m = parts[0] + A parts[1] + B parts[2] +
            C parts[3]`` on the plane ``1/Z = A x + B y + C`` (module docstring).
        frame: ``(H, W)`` the darkness image measured (the photometric set reads it).
        intrinsics: The camera of ``frame``.
        weight: The border weight used.
    """

    parts: np.ndarray = None  # type: ignore[assignment]
    frame: np.ndarray | None = None
    intrinsics: Intrinsics | None = None
    weight: BorderWeight | None = None

    def interaction(self, plane: npt.ArrayLike) -> np.ndarray:
        """``(n + 1, n + 1, 6)`` table of ``L_m`` at the plane ``(A, B, C)`` [1/m]."""
        A, B, C = np.asarray(plane, dtype=float).reshape(3)
        P = self.parts
        return P[0] + A * P[1] + B * P[2] + C * P[3]


def scene_moments(moments: Moments, who: str) -> PhotometricMoments:
    """``moments`` as a scene's measurement (its frame, camera and parts), for ``who``.

    Raises:
        InputError: ``feature set 'NAME': expected the weighted moments of a scene ...``.
    """
    if not isinstance(moments, PhotometricMoments) or moments.frame is None:
        raise InputError(
            f"feature set {who!r}: expected the weighted moments and frame of a scene "
            f"(target.kind: scene), got {type(moments).__name__}"
        )
    return moments


def _rows(M: np.ndarray, a: np.ndarray, b: np.ndarray, axis: int) -> np.ndarray:
    """``∬ I g x^a y^b (row of L_x)`` for the moment table ``M`` of ``I g``: ``(K, 4, 6)``
    split into the constant, ``A``, ``B`` and ``C`` parts. ``axis`` 0: the ``ẋ`` row
    ``[-1/Z, 0, x/Z, xy, -(1 + x^2), y]``; 1: the ``ẏ`` row ``[0, -1/Z, y/Z, 1 + y^2, -xy, -x]``.
    Indices ``-1`` read the zero padding of ``M``."""
    out = np.zeros((len(a), 4, 6))
    inv_z = (M[a + 1, b], M[a, b + 1], M[a, b])  # ∬ g x^a y^b (A x + B y + C), by part
    if axis == 0:
        tz = (M[a + 2, b], M[a + 1, b + 1], M[a + 1, b])  # x / Z
        out[:, 0, 3] = M[a + 1, b + 1]
        out[:, 0, 4] = -(M[a, b] + M[a + 2, b])
        out[:, 0, 5] = M[a, b + 1]
    else:
        tz = (M[a + 1, b + 1], M[a, b + 2], M[a, b + 1])  # y / Z
        out[:, 0, 3] = M[a, b] + M[a, b + 2]
        out[:, 0, 4] = -M[a + 1, b + 1]
        out[:, 0, 5] = -M[a + 1, b]
    for k in range(3):  # A, B, C
        out[:, k + 1, axis] = -inv_z[k]
        out[:, k + 1, 2] = tz[k]
    return out


def _divergence(M: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``∬ I w x^p y^q div(L_x)``, ``div = [-A, -B, 3A x + 3B y + 2C, 3y, -3x, 0]``."""
    out = np.zeros((len(p), 4, 6))
    out[:, 0, 3] = 3.0 * M[p, q + 1]
    out[:, 0, 4] = -3.0 * M[p + 1, q]
    out[:, 1, 0] = -M[p, q]
    out[:, 2, 1] = -M[p, q]
    out[:, 1, 2] = 3.0 * M[p + 1, q]
    out[:, 2, 2] = 3.0 * M[p, q + 1]
    out[:, 3, 2] = 2.0 * M[p, q]
    return out


def interaction_parts(Mw: np.ndarray, Mx: np.ndarray, My: np.ndarray, order: int) -> np.ndarray:
    """The ``(4, n + 1, n + 1, 6)`` parts of ``L_m`` (``n = order``) from the moment tables
    of ``I w``, ``I ∂w/∂x``, ``I ∂w/∂y`` of order ``n + 2`` (module docstring)."""
    n3 = order + 3
    pad = np.zeros((3, n3 + 2, n3 + 2))  # index -1 and n + 3, n + 4 read zeros
    for k, M in enumerate((Mw, Mx, My)):
        pad[k, :n3, :n3] = M[:n3, :n3]
    Pw, Px, Py = pad
    p, q = np.nonzero(triangle_mask(order))
    L = (
        _rows(Px, p, q, 0)
        + p[:, None, None] * _rows(Pw, p - 1, q, 0)
        + _rows(Py, p, q, 1)
        + q[:, None, None] * _rows(Pw, p, q - 1, 1)
        + _divergence(Pw, p, q)
    )
    parts = np.zeros((4, order + 1, order + 1, 6))
    parts[:, p, q] = L.transpose(1, 0, 2)
    return parts


def weighted_moments(
    image: npt.ArrayLike,
    intrinsics: Intrinsics,
    order: int,
    weight: BorderWeight,
) -> PhotometricMoments:
    """Weighted moments of a frame up to ``order`` with their interaction-matrix parts.

    Pixel ``(u, v)`` is sampled at its centre ``x = (u - u0) / px``, ``y = (v - v0) / py``
    and weighs ``dA = 1 / (px py)`` (midpoint rule, the same for ``m`` and ``L_m``).

    Args:
        image: ``(H, W)`` intensities ``I`` (the darkness of a frame) at the camera's
            resolution.
        intrinsics: The camera (``W x H``).
        order: Highest total order ``p + q`` of ``m`` and ``L_m``.
        weight: The border weight.
    """
    img = np.asarray(image, dtype=float)
    H, W = img.shape
    expect(
        (W, H) == (intrinsics.width, intrinsics.height),
        "frame",
        f"a {intrinsics.width}x{intrinsics.height} frame",
        f"{W}x{H}",
    )
    n3 = order + 3
    X2, Yw, Yd = _tables(weight, intrinsics, order)
    cols = img @ X2  # (H, 2 (n + 3)): sum over u of I h(u) x^i, and of I h'(u) px x^i
    Mw = (Yw @ cols[:, :n3]).T  # [i, j]: x^i y^j
    Mx = (Yw @ cols[:, n3:]).T
    My = (Yd @ cols[:, :n3]).T
    m = np.where(triangle_mask(order), Mw[: order + 1, : order + 1], 0.0)
    parts = interaction_parts(Mw, Mx, My, order)
    return PhotometricMoments(m, "region", parts, img, intrinsics, weight)
