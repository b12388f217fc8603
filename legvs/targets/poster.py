"""A poster: an image printed on the plane ``z_o = 0``, and its exact view through a homography.

The free-flying camera renders a poster without MuJoCo (:func:`warp`): each pixel is the
mean of ``k x k`` sub-pixel samples, each sample a bilinear read of the poster's darkness at
the point of the plane the sub-pixel's centre sees (the plane-to-image homography, in
floating point: no fixed-point sub-texel grid, so the frame moves continuously under
sub-pixel motion). The poster is read at one level of its area-averaged pyramid (8-bit, as
a texture holds it), chosen once from the goal view (:meth:`Poster.level_for`): the level
the arm's scene prints as its texture, so both simulators see the same texels; the area
filtering a renderer's mipmaps add beyond it is left out (the level is chosen so that a
texel covers about a pixel at the goal, where mipmaps read that level). Grey levels follow
the printed plate of the arm's scene (:data:`legvs.targets.printing.PLATE_WHITE` times
``1 - darkness``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from legvs.camera.intrinsics import Intrinsics
from legvs.core.kernel import kernel
from legvs.errors import expect


@dataclass(frozen=True)
class Poster:
    """A darkness image printed ``width`` metres wide, centred on the target frame's origin.

    Attributes:
        darkness: ``(H, W)`` in ``[0, 1]`` (1 = black), row ``r`` along ``+Y``, column ``c``
            along ``+X`` of the target frame, as printed (8-bit grey levels).
        width: Printed width [m]; the height follows the image's aspect.
    """

    darkness: np.ndarray
    width: float

    def __post_init__(self) -> None:
        d = np.ascontiguousarray(self.darkness, dtype=np.float32)
        expect(
            d.ndim == 2 and min(d.shape) >= 2, "target.image", "an image of 2x2 or more", d.shape
        )
        d.flags.writeable = False
        object.__setattr__(self, "darkness", d)

    @property
    def height(self) -> float:
        """Printed height [m]."""
        return self.width * self.darkness.shape[0] / self.darkness.shape[1]

    @property
    def texel(self) -> float:
        """Side of one texel [m]."""
        return self.width / self.darkness.shape[1]

    @property
    def corners(self) -> np.ndarray:
        """``(4, 2)`` corners in the target frame [m], counter-clockwise from ``(-w/2, -h/2)``."""
        w, h = self.width / 2, self.height / 2
        return np.array([[-w, -h], [w, -h], [w, h], [-w, h]])

    @functools.cached_property
    def pyramid(self) -> tuple[np.ndarray, ...]:
        """Area-averaged levels, 8-bit like a texture: level ``l`` has texels ``2^l`` times
        larger (to 8 texels), and covers the same width (an odd last column or row is
        dropped, so the width can shrink by less than a texel of the level)."""
        import cv2  # rendering a poster needs OpenCV, validating a scenario does not

        levels = [self.darkness]
        while min(levels[-1].shape) >= 16:
            d = levels[-1]
            h, w = d.shape[0] // 2, d.shape[1] // 2
            half = cv2.resize(d[: 2 * h, : 2 * w], (w, h), interpolation=cv2.INTER_AREA)
            levels.append((np.round(255.0 * half) / 255.0).astype(np.float32))
        for level in levels:
            level.flags.writeable = False
        return tuple(levels)

    def level_for(self, sample: float) -> int:
        """The pyramid level whose texel is the largest not above ``sample`` [m] (the side
        a sample covers on the poster): no coarser than the sampling, and at most twice
        finer, so the samples alias little."""
        ratio = sample / self.texel
        level = math.floor(math.log2(ratio)) if ratio >= 1 else 0
        return min(level, len(self.pyramid) - 1)


@kernel(loop=True)
def _warp(D: np.ndarray, M: np.ndarray, H: int, W: int, k: int) -> np.ndarray:
    """``(H, W)`` mean darkness of ``k x k`` bilinear samples per pixel; ``M`` maps the
    sub-pixel grid ``(U, V, 1)`` to texel coordinates ``(c, r)`` (centres at integers).
    Off the poster is the white plate (0); its outer half-texel fades to it."""
    out = np.zeros((H, W))
    Hp, Wp = D.shape
    inv = 1.0 / (k * k)
    for v in range(H):
        for j in range(k):
            V = v * k + j
            bz = M[2, 1] * V + M[2, 2]
            bc = M[0, 1] * V + M[0, 2]
            br = M[1, 1] * V + M[1, 2]
            for u in range(W):
                acc = 0.0
                for i in range(k):
                    U = u * k + i
                    z = 1.0 / (M[2, 0] * U + bz)
                    c = (M[0, 0] * U + bc) * z
                    r = (M[1, 0] * U + br) * z
                    if c >= 0.0 and r >= 0.0 and c < Wp - 1 and r < Hp - 1:  # inside
                        ic, ir = int(c), int(r)
                        fc, fr = c - ic, r - ir
                        a0 = D[ir, ic] + fc * (D[ir, ic + 1] - D[ir, ic])
                        a1 = D[ir + 1, ic] + fc * (D[ir + 1, ic + 1] - D[ir + 1, ic])
                        acc += a0 + fr * (a1 - a0)
                    elif c > -1.0 and r > -1.0 and c < Wp and r < Hp:  # the outer half-texel
                        c0, r0 = math.floor(c), math.floor(r)
                        fc, fr = c - c0, r - r0
                        ic, ir = int(c0), int(r0)
                        if ir >= 0:
                            if ic >= 0:
                                acc += (1.0 - fr) * (1.0 - fc) * D[ir, ic]
                            if ic + 1 < Wp:
                                acc += (1.0 - fr) * fc * D[ir, ic + 1]
                        if ir + 1 < Hp:
                            if ic >= 0:
                                acc += fr * (1.0 - fc) * D[ir + 1, ic]
                            if ic + 1 < Wp:
                                acc += fr * fc * D[ir + 1, ic + 1]
                out[v, u] += acc * inv
    return out


def warp(
    poster: Poster, H_xy: np.ndarray, intrinsics: Intrinsics, k: int, level: int
) -> np.ndarray:
    """The darkness a camera sees of ``poster``: ``(H, W)`` at the camera's resolution.

    Args:
        poster: The poster.
        H_xy: ``(3, 3)`` plane-to-image homography, ``(x, y, 1) ~ H (X, Y, 1)`` with ``(X, Y)``
            [m] in the target frame and ``(x, y)`` normalized image coordinates.
        intrinsics: The camera.
        k: Sub-pixels per pixel side (area filtering), >= 1.
        level: Pyramid level read (:meth:`Poster.level_for`).
    """
    D = poster.pyramid[level]
    t = poster.texel * 2**level
    x0, y0 = -poster.width / 2, -poster.height / 2
    # texel (c, r) <- plane (X, Y): c = (X - x0) / t - 1/2
    S = np.array([[1.0 / t, 0.0, -x0 / t - 0.5], [0.0, 1.0 / t, -y0 / t - 0.5], [0.0, 0.0, 1.0]])
    # normalized (x, y) <- sub-pixel (U, V): pixel u = (U + 1/2) / k - 1/2, x = (u - u0) / px
    Kinv = np.array([
        [1.0 / (k * intrinsics.px), 0.0, ((0.5 / k - 0.5) - intrinsics.u0) / intrinsics.px],
        [0.0, 1.0 / (k * intrinsics.py), ((0.5 / k - 0.5) - intrinsics.v0) / intrinsics.py],
        [0.0, 0.0, 1.0],
    ])  # fmt: skip
    M = S @ np.linalg.inv(np.asarray(H_xy, dtype=float)) @ Kinv
    return _warp(D, np.ascontiguousarray(M), intrinsics.height, intrinsics.width, int(k))
