"""Pinhole camera intrinsics and the frame conventions shared by every module.

Vision convention: x right, y down, z forward along the optical axis. Normalized image
coordinates are ``x = (u - u0) / px``, ``y = (v - v0) / py`` with ``(u, v)`` in pixels and
pixel ``(i, j)`` (column ``i``, row ``j``) covering ``[i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]``.

MuJoCo cameras look along -z with +y up, so a vector expressed in a MuJoCo camera frame is
mapped to the vision frame by :data:`R_MUJOCO_VISION` (``R_vision_mujoco`` equals its
transpose, which is itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from legvs.core.kernel import kernel
from legvs.errors import expect

#: Rotation taking MuJoCo-camera coordinates to vision-camera coordinates.
R_MUJOCO_VISION = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of an image of ``width x height`` pixels.

    Attributes:
        px: Focal length along u [pixel per unit of normalized coordinate].
        py: Focal length along v [pixel].
        u0: Principal point column [pixel].
        v0: Principal point row [pixel].
        width: Image width [pixel].
        height: Image height [pixel].
    """

    px: float
    py: float
    u0: float
    v0: float
    width: int
    height: int

    def __post_init__(self) -> None:
        expect(
            self.px > 0 and self.py > 0,
            "intrinsics.px/py",
            "positive focal lengths",
            (self.px, self.py),
        )
        expect(
            self.width > 0 and self.height > 0,
            "intrinsics.width/height",
            "a positive resolution",
            (self.width, self.height),
        )

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float) -> Intrinsics:
        """Intrinsics of a MuJoCo camera: square pixels, ``py = (H/2) / tan(fovy/2)``.

        The principal point is the image centre, ``((W - 1)/2, (H - 1)/2)`` in the pixel-centre
        convention of this module (MuJoCo renders a symmetric frustum).
        """
        expect(0.0 < fovy_deg < 180.0, "fovy", "a vertical field of view in (0, 180) deg", fovy_deg)
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, int(width), int(height))

    def crop(self, u0: int, v0: int, u1: int, v1: int) -> Intrinsics:
        """The intrinsics of the sub-image of columns ``[u0, u1)`` and rows ``[v0, v1)``: the
        principal point shifted into it, so normalized coordinates are unchanged."""
        return Intrinsics(self.px, self.py, self.u0 - u0, self.v0 - v0, u1 - u0, v1 - v0)

    def to_normalized(self, uv: npt.ArrayLike) -> np.ndarray:
        """Pixels ``(N, 2)`` -> normalized coordinates ``(N, 2)``."""
        uv = np.asarray(uv, dtype=float)
        return np.stack([(uv[..., 0] - self.u0) / self.px, (uv[..., 1] - self.v0) / self.py], -1)

    def to_pixels(self, xy: npt.ArrayLike) -> np.ndarray:
        """Normalized coordinates ``(N, 2)`` -> pixels ``(N, 2)``."""
        xy = np.asarray(xy, dtype=float)
        return np.stack([self.u0 + self.px * xy[..., 0], self.v0 + self.py * xy[..., 1]], -1)

    def in_view(self, xy: npt.ArrayLike, margin_px: float = 0.0) -> bool:
        """True when every normalized point projects inside the image (minus a margin)."""
        xy = np.ascontiguousarray(xy, dtype=float).reshape(-1, 2)
        return pixels_inside(xy, *self.view_box(margin_px))

    def view_box(self, margin_px: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(intr, box)`` for :func:`pixels_inside`: ``(u0, px, v0, py)`` and the pixel
        bounds ``(u_lo, u_hi, v_lo, v_hi)`` of the image less ``margin_px``."""
        lo = -0.5 + margin_px
        box = np.array([lo, self.width - 0.5 - margin_px, lo, self.height - 0.5 - margin_px])
        return np.array([self.u0, self.px, self.v0, self.py]), box


@kernel(loop=True)
def pixels_inside(xy: np.ndarray, intr: np.ndarray, box: np.ndarray) -> bool:
    """All pixels ``(u0 + px x, v0 + py y)`` within ``box = (u_lo, u_hi, v_lo, v_hi)``."""
    for k in range(xy.shape[0]):
        u = intr[0] + intr[1] * xy[k, 0]
        v = intr[2] + intr[3] * xy[k, 1]
        if not (box[0] <= u <= box[1] and box[2] <= v <= box[3]):
            return False
    return True
