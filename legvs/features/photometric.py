"""Direct photometric visual servoing: the pixel intensities are the features.

Collewet & Marchand, "Photometric visual servoing", IEEE T-RO 27(4), 2011: ``s = I`` on a grid
of pixels and, under brightness constancy ``dI/dt = -∇I · ẋ``,

    L_I = -(I_x L_x + I_y L_y),                                   (k, 6)

with ``L_x``, ``L_y`` the two rows of a point's interaction matrix at the pixel and its depth
``1/Z = A x + B y + C`` on the target plane, and ``(I_x, I_y)`` the image gradient in
normalized coordinates. The accurate, narrow-basin baseline of dense servoing; with the law's
``levenberg-marquardt`` inverse it is the paper's scheme (``docs/scenes.md``).

A :class:`~legvs.features.base.FrameFeatureSet`: it reads the frame and camera of a scene's
view (:class:`legvs.moments.photometric.PhotometricMoments`), so it runs on the kind
``scene`` only.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from legvs.errors import InputError, expect
from legvs.features.base import FeatureSet, FeatureValue, FrameFeatureSet, bound_state
from legvs.moments.photometric import PhotometricMoments

GRADIENTS: tuple[str, ...] = ("sobel", "central", "7tap")
#: Taps of the 7-tap derivative filter (the reference C++ library's ``derivativeFilterX``):
#: ``(2047 (I[+1] - I[-1]) + 913 (I[+2] - I[-2]) + 112 (I[+3] - I[-3])) / 8418``, exact on
#: a ramp (``8418 = 2 (2047 + 2 x 913 + 3 x 112)``).
TAPS_7 = (2047.0 / 8418.0, 913.0 / 8418.0, 112.0 / 8418.0)
#: Most pixels the automatic stride keeps.
MAX_PIXELS = 2500


def image_gradient(D: np.ndarray, how: str) -> tuple[np.ndarray, np.ndarray]:
    """``(dD/du, dD/dv)`` [per pixel]: the 3x3 Sobel filter divided by 8, central
    differences, or the 7-tap derivative (:data:`TAPS_7`); zero where a filter leaves the
    image."""
    if how == "sobel":
        import cv2

        gu = cv2.Sobel(D, cv2.CV_64F, 1, 0, ksize=3) / 8.0
        return gu, cv2.Sobel(D, cv2.CV_64F, 0, 1, ksize=3) / 8.0
    gu, gv = np.zeros_like(D), np.zeros_like(D)
    if how == "central":
        gu[:, 1:-1] = 0.5 * (D[:, 2:] - D[:, :-2])
        gv[1:-1] = 0.5 * (D[2:] - D[:-2])
        return gu, gv
    H, W = D.shape
    for k, a in enumerate(TAPS_7, start=1):
        gu[:, 3 : W - 3] += a * (D[:, 3 + k : W - 3 + k] - D[:, 3 - k : W - 3 - k])
        gv[3 : H - 3] += a * (D[3 + k : H - 3 + k] - D[3 - k : H - 3 - k])
    return gu, gv


@dataclass(frozen=True)
class PixelValue(FeatureValue):
    """The features of :class:`PhotometricFeatures`: intensities, none of them an angle, so
    ``s - s*`` needs no wrapping (one array operation over the thousands of pixels)."""

    def error(self, s_star: npt.ArrayLike) -> np.ndarray:
        """``s - s*``."""
        return self.s - np.asarray(s_star, dtype=float)


@dataclass(frozen=True)
class PhotometricFeatures(FrameFeatureSet):
    """Pixel intensities on a grid (Collewet & Marchand 2011).

    Attributes:
        gradient: ``sobel`` (3x3), ``central`` differences, or ``7tap``, the reference C++
            library's derivative filter (with ``stride: 1``, ``border: 10`` this set is its
            luminance feature: ``tests/features/test_scene_sets.py``).
        stride: Keep every ``stride``-th pixel along rows and columns; 0 picks the smallest
            stride that keeps at most 2500 pixels.
        border: Pixels left out along the image border [pixel] (the gradient's support, and
            content entering the view).
        grid: ``(rows, cols)`` of the kept pixels (set by :meth:`bind`).
    """

    name: ClassVar[str] = "photometric"
    gradient: str = "sobel"
    stride: int = 0
    border: int = 8
    grid: tuple[tuple[int, ...], tuple[int, ...]] = bound_state(((), ()))

    def __post_init__(self) -> None:
        expect(self.gradient in GRADIENTS, "options.gradient", f"one of {GRADIENTS}", self.gradient)
        expect(
            isinstance(self.stride, int) and self.stride >= 0,
            "options.stride",
            "an integer >= 0 (0: automatic)",
            self.stride,
        )
        expect(
            isinstance(self.border, int) and self.border >= 1,
            "options.border",
            "an integer >= 1 px",
            self.border,
        )

    def names(self) -> tuple[str, ...]:
        rows, cols = self.grid
        return tuple(f"I{v}_{u}" for v in rows for u in cols)

    def moment_order(self) -> int:
        return 0

    def angles(self) -> tuple[bool, ...]:
        return (False,) * (len(self.grid[0]) * len(self.grid[1]))

    def options(self) -> dict[str, object]:
        return {"gradient": self.gradient, "stride": self.stride, "border": self.border}

    def bind_view(self, view: PhotometricMoments, z_star: float) -> FeatureSet:
        """Fix the pixel grid from the desired frame's size."""
        H, W = view.frame.shape  # type: ignore[union-attr]
        b = self.border
        expect(2 * b < min(H, W) - 1, "options.border", f"a border below {min(H, W) // 2} px", b)
        stride = self.stride
        if stride == 0:
            stride = 1
            while len(range(b, H - b, stride)) * len(range(b, W - b, stride)) > MAX_PIXELS:
                stride += 1
        grid = (tuple(range(b, H - b, stride)), tuple(range(b, W - b, stride)))
        return dataclasses.replace(self, z_star=float(z_star), a_star=1.0, grid=grid)

    def evaluate_view(self, view: PhotometricMoments, plane: npt.ArrayLike) -> FeatureValue:
        """``s = I`` on the grid and ``L_I`` at the plane ``(A, B, C)`` [1/m] (module
        docstring)."""
        if not self.grid[0]:
            raise InputError("feature set 'photometric': call bind(desired, z_star) first")
        D, intr = view.frame, view.intrinsics
        rows, cols = np.array(self.grid[0]), np.array(self.grid[1])
        gu, gv = image_gradient(np.asarray(D, dtype=float), self.gradient)
        Ix = (gu[np.ix_(rows, cols)] * intr.px).ravel()  # type: ignore[union-attr]
        Iy = (gv[np.ix_(rows, cols)] * intr.py).ravel()  # type: ignore[union-attr]
        x = np.broadcast_to((cols - intr.u0) / intr.px, (len(rows), len(cols))).ravel()  # type: ignore[union-attr]
        y = np.broadcast_to(((rows - intr.v0) / intr.py)[:, None], (len(rows), len(cols))).ravel()  # type: ignore[union-attr]
        A, B, C = np.asarray(plane, dtype=float).reshape(3)
        iz = A * x + B * y + C
        L = np.empty((len(x), 6))
        L[:, 0] = Ix * iz
        L[:, 1] = Iy * iz
        L[:, 2] = -(Ix * x + Iy * y) * iz
        L[:, 3] = -Ix * x * y - Iy * (1.0 + y * y)
        L[:, 4] = Ix * (1.0 + x * x) + Iy * x * y
        L[:, 5] = -Ix * y + Iy * x
        s = np.asarray(D, dtype=float)[np.ix_(rows, cols)].ravel()
        names, angles = self._layout
        return PixelValue(names, s, L, angles)
