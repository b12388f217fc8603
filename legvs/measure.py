"""The target measured in a real (calibrated, possibly distorted) camera frame.

:class:`TargetMeasurer` turns one frame into image points, undistorted normalized
coordinates and moments, using the segmentation of :mod:`legvs.vision` (dark-ink threshold,
border-free connected components) and a :class:`legvs.calibration.Calibration`:

* **points** (dots): each dot's centroid ``(u, v)`` is measured in the frame as it is
  (distorted), then undistorted with ``cv2.undistortPoints``
  (:meth:`Calibration.undistort_points`); the discrete moments are those of the
  undistorted points. Centroids are ``weighted`` (default): the mean of the pixel centres
  of the dot and a 2-pixel ring around it, each weighted by its ink coverage
  ``w = clip((g_bg - g) / (g_bg - g_ink), 0, 1)`` with ``g_bg`` the median grey level of
  the window's border and ``g_ink`` the median of the dot's thresholded pixels. On
  anti-aliased dots of radius 5-8 px this is within 0.015 px of the drawn centre (20
  random poses, fx = 500, with or without distortion), against 0.24 px for the ``binary``
  centroid (mean of the thresholded pixels: what
  :func:`legvs.vision.detect_dots` and ``legvs run`` use, kept to replay simulated runs).
* **region** (a filled polygon): the frame is first remapped to an ideal pinhole image with
  the same camera matrix (:meth:`Calibration.undistort_image`, bilinear), then the region's
  moments are integrated over its pixels (:func:`legvs.moments.image_moments`), each
  weighted by its ink coverage (``weighted``) or counted 1 (``binary``). The remap
  resamples the image, which blurs edges by at most a pixel and keeps their area: measured
  on drawn polygons (the frames of ``tests/test_detect.py``), the weighted centroid stays
  within 0.019 px of the truth without distortion and 0.022 px with ``k1 = -0.25``
  (binary: 0.13 and 0.21 px); docs/real-robot.md has the table. Remapping the weights instead
  (moments of the distorted image with a per-pixel Jacobian) would avoid the resampling,
  but needs the distortion's Jacobian on every pixel: the remap is one OpenCV call.

A wrong number of dots, or no region fully inside the image, raises
:class:`legvs.errors.TargetLost`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from legvs.calibration import Calibration
from legvs.errors import InputError, TargetLost
from legvs.moments.geometric import Moments, image_moments, points_moments
from legvs.vision import (
    CENTROIDS,
    RING_PX,
    Blob,
    VisionConfig,
    centroids,
    components,
    coverage,
    grey_frame,
    ink_mask,
)


@dataclass(frozen=True)
class Measurement:
    """The target in one frame.

    Attributes:
        uv: ``(N, 2)`` dot centroids, or ``(1, 2)`` the region's centroid, in the frame as
            captured (distorted) [pixel].
        xy: ``(N, 2)`` the same, undistorted, in normalized coordinates.
        moments: Moments of the target in undistorted normalized coordinates.
    """

    uv: np.ndarray
    xy: np.ndarray
    moments: Moments


@dataclass(frozen=True)
class TargetMeasurer:
    """Measures a target in frames of a calibrated camera.

    Attributes:
        calibration: The camera (its size is checked against every frame).
        kind: ``points`` (``n_points`` dots) or ``region`` (one filled shape).
        n_points: Number of dots (``points``).
        order: Order of the moment tables.
        vision: Threshold and smallest component (its noise settings are not used).
        centroid: ``weighted`` (grey-level coverage) or ``binary`` (thresholded pixels).
    """

    calibration: Calibration
    kind: str
    n_points: int
    order: int
    vision: VisionConfig = field(default_factory=VisionConfig)
    centroid: str = "weighted"

    def __post_init__(self) -> None:
        if self.kind not in ("points", "region"):
            raise InputError(f"target.kind: expected points or region, got {self.kind!r}")
        if self.centroid not in CENTROIDS:
            raise InputError(f"centroid: expected one of {list(CENTROIDS)}, got {self.centroid!r}")

    def measure(self, frame: npt.ArrayLike, what: str = "frame") -> Measurement:
        """Image points, undistorted coordinates and moments of the target in ``frame``.

        Args:
            frame: ``(H, W, 3)`` RGB or ``(H, W)`` grey uint8 image of the calibrated size.
            what: How to name the frame in an error message.

        Raises:
            InputError: for a frame of another size than the calibration's.
            TargetLost: when the target is not found (wrong number of dots, no region).
        """
        grey = grey_frame(frame)
        self.calibration.check_frame(grey.shape, what)
        if self.kind == "points":
            return self._dots(grey)
        return self._region(grey)

    def _blobs(self, grey: np.ndarray, expected: int, noun: str) -> list[Blob]:
        blobs = components(ink_mask(grey, self.vision), self.vision.min_area_px)
        if len(blobs) != expected:
            raise TargetLost(f"expected {expected} {noun} inside the image, found {len(blobs)}")
        return blobs

    def _dots(self, grey: np.ndarray) -> Measurement:
        blobs = self._blobs(grey, self.n_points, "dots")
        uv = centroids(grey, blobs, self.centroid)
        xy = self.calibration.undistort_points(uv)
        return Measurement(uv, xy, points_moments(xy, self.order))

    def _region(self, grey: np.ndarray) -> Measurement:
        pin_grey = self.calibration.undistort_image(grey)
        (b,) = self._blobs(pin_grey, 1, "region")
        intr = self.calibration.intrinsics()
        if self.centroid == "binary":
            x0, y0, weights = b.x0, b.y0, b.mask.astype(float)
        else:
            x0, y0, weights = coverage(pin_grey, b, RING_PX)
        h, w = weights.shape
        crop = type(intr)(intr.px, intr.py, intr.u0 - x0, intr.v0 - y0, w, h)
        m = image_moments(weights, crop, self.order)
        xy = np.array([[m.m[1, 0] / m.m[0, 0], m.m[0, 1] / m.m[0, 0]]])
        return Measurement(self.calibration.distort_points(xy), xy, m)
