"""Grey-level frame noise on a dense target, for the free-flying camera (no rendering).

A rendered frame of a printed target is ``I = G (1 - d) + eps`` over the pixels, ``d`` each
pixel's ink darkness, ``G`` the plate white (:data:`PLATE_WHITE` grey levels) and ``eps``
i.i.d. ``N(0, sigma^2)`` frame noise. :func:`legvs.vision.dense.dense_moments` weighs each
pixel of a window by ``w = (G_hat - I) / G_hat``, ``G_hat = G + delta`` the median of the
window's border ring, and integrates over each pixel's footprint:

    m_hat = (delta M_win + G m - N) / (G + delta),
    N_pq = sum_ij eps_ij X_ip Y_jq,    X_ip = ∫_col i x^p dx,  Y_jq = ∫_row j y^q dy,

with ``m`` the moments of the noise-free frame and ``M_win`` those of the whole window
(every weight 1). Since ``N`` is linear in the i.i.d. ``eps``, it is Gaussian with
``Cov(N_pq, N_p'q') = sigma^2 Sx[p, p'] Sy[q, q']``, ``Sx = X^T X`` and ``Sy = Y^T Y``
(``(n+1) x (n+1)`` Gram matrices of the window's columns and rows), so
``N = Ax Z Ay^T`` with ``Ax Ax^T = Sx``, ``Ay Ay^T = Sy`` and ``Z`` an ``(n+1) x (n+1)``
standard normal matrix has exactly its distribution, at a cost independent of the window's
size. ``delta`` is the median of ``n_ring`` noisy samples: ``N(0, (pi / 2) sigma^2 /
n_ring)`` (asymptotic variance of a median; drawn independent of ``N``: the ring is a few
per cent of the window's pixels).

The free-flying camera takes ``m`` as the exact moments of the printed shape (an ideal
area-sampling camera, up to its own pixelization error: ``reports/dense-targets.md``), and the
window as the one ``dense_moments`` finds: the bounding box of the projected ink, grown by
the box blur's reach and the margin. Frames are real-valued (no 8-bit rounding; for
``sigma >= 0.5`` grey levels rounding adds about ``1/12`` grey level² to the variance).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import TargetLost, expect
from legvs.moments.geometric import Moments, pixel_integrals, triangle_mask
from legvs.targets.printing import PLATE_WHITE
from legvs.vision.dense import BLUR_PX, DenseConfig

#: Pixels the window of ``dense_moments`` reaches beyond the ink: half its box blur (2 px,
#: where the ink is dark enough to cross the detection level) plus its margin (4 px).
WINDOW_GROWTH_PX = BLUR_PX // 2 + DenseConfig().margin_px


@dataclass(frozen=True)
class FrameNoise:
    """Gaussian noise on the grey levels of the frames of a dense target.

    Attributes:
        sigma: Standard deviation [grey levels].
        white: Plate white ``G`` [grey levels].
        growth_px: Window growth around the ink's bounding box [pixel].
    """

    sigma: float
    white: float = PLATE_WHITE
    growth_px: int = WINDOW_GROWTH_PX

    def __post_init__(self) -> None:
        expect(self.sigma >= 0, "noise.frame_sigma", "a standard deviation >= 0", self.sigma)
        expect(self.white > 0, "white", "a positive grey level", self.white)


def measurement_window(
    xy_ink: npt.ArrayLike, intrinsics: Intrinsics, growth_px: int = WINDOW_GROWTH_PX
) -> tuple[int, int, int, int]:
    """The window ``(u0, v0, u1, v1)`` (columns ``[u0, u1)``) around the ink seen at ``xy_ink``.

    Pixel ``i`` covers ``[i - 1/2, i + 1/2]`` in pixel coordinates.

    Args:
        xy_ink: ``(N, 2)`` normalized images of points whose convex hull holds the ink.
        intrinsics: Camera intrinsics.
        growth_px: Growth around the ink's pixels.

    Raises:
        TargetLost: when the window leaves the image, as in ``dense_moments``.
    """
    uv = intrinsics.to_pixels(np.asarray(xy_ink, dtype=float))
    # first and last pixels holding ink (an ink edge on a pixel boundary takes no pixel)
    lo = np.floor(uv.min(axis=0) + 0.5).astype(int) - growth_px
    hi = np.ceil(uv.max(axis=0) + 0.5).astype(int) - 1 + growth_px + 1
    if lo[0] < 0 or lo[1] < 0 or hi[0] > intrinsics.width or hi[1] > intrinsics.height:
        raise TargetLost("target (with its margin) touches the image border")
    return int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])


@functools.lru_cache(maxsize=256)
def _axis(n_pix: int, c0: float, f: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """For one axis of a window: ``A`` with ``A A^T = F^T F`` (symmetric square root of the
    Gram matrix, exact for a singular one) and ``sum_i F_ip``, ``F`` its pixel integrals.
    Cached: near the goal the window stays the same for many frames."""
    F = pixel_integrals(n_pix, c0, f, order)
    lam, V = np.linalg.eigh(F.T @ F)
    return V * np.sqrt(np.clip(lam, 0.0, None)), F.sum(axis=0)


def noisy_moments(
    m: Moments,
    window: tuple[int, int, int, int],
    intrinsics: Intrinsics,
    noise: FrameNoise,
    rng: np.random.Generator,
) -> Moments:
    """The grey-level moments ``dense_moments`` would measure with frame noise (module doc).

    Args:
        m: Moments of the noise-free frame (normalized coordinates).
        window: The measurement window (:func:`measurement_window`).
        intrinsics: Camera intrinsics.
        noise: The frame noise.
        rng: Generator of the draws.

    Returns:
        A table of the same order as ``m``.
    """
    if noise.sigma == 0:
        return m
    n = m.order
    u0, v0, u1, v1 = window
    Ax, sx = _axis(u1 - u0, intrinsics.u0 - u0, intrinsics.px, n)  # columns
    Ay, sy = _axis(v1 - v0, intrinsics.v0 - v0, intrinsics.py, n)  # rows
    N = noise.sigma * (Ax @ rng.standard_normal((n + 1, n + 1)) @ Ay.T)
    M_win = np.outer(sx, sy)  # moments of the all-ones window
    n_ring = 2 * (u1 - u0) + 2 * (v1 - v0) - 4
    delta = noise.sigma * math.sqrt(math.pi / (2 * n_ring)) * rng.standard_normal()
    G = noise.white
    table = (delta * M_win + G * m.m - N) / (G + delta)
    return Moments(np.where(triangle_mask(n), table, 0.0), m.kind)
