"""Segmentation of the target in a rendered (or real) frame, with OpenCV.

Pipeline: grey level -> dark-ink threshold (fixed or Otsu) -> 8-connected components (from
their outer contours) -> components touching the image border or smaller than
``min_area_px`` dropped -> either
the dots' sub-pixel centroids (mean of their pixel centres) or the region's mask, whose
moments are integrated exactly in normalized coordinates up to any order
(:func:`legvs.moments.image_moments`; ``cv2.moments`` stops at order 3).

Moments need no correspondence between the dots of two frames: ``m_pq = sum_k x_k^p y_k^q``
is the same for any order of the dots, so detections are never matched to the target's
points for control. (The backend orders them by proximity to the previous frame only to
draw image trajectories.) A wrong number of dots, no region, or a region touching the
border raises :class:`legvs.errors.TargetLost`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError, TargetLost
from legvs.moments.geometric import Moments, image_moments, points_moments
from legvs.vision.config import CENTROIDS, RING_PX, VisionConfig  # noqa: F401

if TYPE_CHECKING:
    from legvs.camera.calibration import Calibration


@dataclass(frozen=True)
class Detection:
    """The target found in one frame.

    Attributes:
        uv: ``(N, 2)`` dot centroids, or ``(1, 2)`` the region's centroid [pixel].
        xy: The same in normalized coordinates.
        moments: Moments of the detected target (discrete for dots, dense for a region).
        mask: The ink mask (``(H, W)`` bool).
    """

    uv: np.ndarray
    xy: np.ndarray
    moments: Moments
    mask: np.ndarray


def area_resize(rgb: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """A frame rendered at a multiple of the camera's resolution, area-averaged to it."""
    img = np.asarray(rgb)
    if img.shape[1] == intrinsics.width:
        return img
    return cv2.resize(img, (intrinsics.width, intrinsics.height), interpolation=cv2.INTER_AREA)


def ink_mask(
    rgb: npt.ArrayLike, config: VisionConfig, rng: np.random.Generator | None = None
) -> np.ndarray:
    """Boolean ``(H, W)`` mask of the dark pixels of an RGB (or grey) frame."""
    return threshold(noisy_grey(rgb, config, rng), config)


def noisy_grey(
    rgb: npt.ArrayLike, config: VisionConfig, rng: np.random.Generator | None = None
) -> np.ndarray:
    """``(H, W)`` uint8 grey frame, with the configured Gaussian frame noise added."""
    grey = grey_frame(rgb)
    if config.frame_noise > 0:
        rng = rng or np.random.default_rng(0)
        noisy = grey.astype(np.float32) + rng.normal(0.0, config.frame_noise, grey.shape)
        grey = np.clip(noisy, 0, 255).astype(np.uint8)
    return grey


def threshold(grey: np.ndarray, config: VisionConfig) -> np.ndarray:
    """Boolean mask of the grey frame's ink (below the threshold, or Otsu's)."""
    if config.threshold == "otsu":
        _, binary = cv2.threshold(grey, 0, 1, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    else:
        _, binary = cv2.threshold(grey, float(config.threshold), 1, cv2.THRESH_BINARY_INV)
    return binary.astype(bool)


@dataclass(frozen=True)
class Blob:
    """One connected ink component.

    Attributes:
        x0, y0: Column and row of its bounding box's top-left pixel.
        mask: ``(h, w)`` bool, its pixels inside the bounding box.
        centroid: ``(2,)`` mean of its pixel centres ``(u, v)`` [pixel].
    """

    x0: int
    y0: int
    mask: np.ndarray
    centroid: np.ndarray


def components(mask: np.ndarray, min_area_px: int) -> list[Blob]:
    """The 8-connected components not touching the border and of at least ``min_area_px``.

    Components are found by their outer contours (``cv2.findContours``, cheaper than
    ``connectedComponentsWithStats`` on a sparse mask), each filled inside its
    bounding box and intersected with the mask, so holes stay holes.
    """
    binary = mask.astype(np.uint8)
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    H, W = mask.shape
    blobs = []
    for c in contours:
        x, y, w, h = cv2.boundingRect(c)
        if x == 0 or y == 0 or x + w == W or y + h == H:
            continue  # touches the border: possibly cut by the image edge
        fill = np.zeros((h, w), np.uint8)
        cv2.drawContours(fill, [c], 0, 1, thickness=-1, offset=(-x, -y))
        pix = (fill & binary[y : y + h, x : x + w]).astype(bool)
        rows, cols = np.nonzero(pix)
        if len(rows) < min_area_px:
            continue
        blobs.append(Blob(x, y, pix, np.array([x + cols.mean(), y + rows.mean()])))
    return blobs


#: Most pixels of a frame that a real camera's measurement accepts (a 16k x 16k image).
MAX_FRAME_PIXELS = 16384 * 16384


def camera_frame(frame: npt.ArrayLike, what: str = "frame") -> np.ndarray:
    """A camera frame checked for measuring: ``(H, W)`` grey, ``(H, W, 3)`` RGB or
    ``(H, W, 4)`` RGBA, of 8-bit grey levels.

    ``uint8`` frames are taken as they are; ``uint16`` frames (16-bit cameras) are scaled
    to 8 bits; other integer frames and float frames must hold grey levels in ``[0, 255]``
    (a float frame in ``[0, 1]`` is refused: it would be all ink).

    Raises:
        InputError: any other array (shape, dtype, values), naming ``what``.
    """
    if isinstance(frame, np.ndarray):
        img = frame
    else:
        try:
            img = np.asarray(frame)
        except (TypeError, ValueError):
            raise InputError(
                f"{what}: expected an image array, got {type(frame).__name__}"
            ) from None
    shape_ok = img.ndim == 2 or (img.ndim == 3 and img.shape[2] in (3, 4))
    if not shape_ok or min(img.shape[:2], default=0) < 1:
        raise InputError(
            f"{what}: expected an (H, W) grey or (H, W, 3) RGB image, got shape {img.shape}"
        )
    if img.shape[0] * img.shape[1] > MAX_FRAME_PIXELS:
        raise InputError(
            f"{what}: expected at most {MAX_FRAME_PIXELS} pixels, got {img.shape[1]}x{img.shape[0]}"
        )
    if img.dtype == np.uint8:
        return img
    if img.dtype == np.uint16:
        return (img >> 8).astype(np.uint8)
    if img.dtype.kind in "iu":  # integer grey levels (e.g. a list of ints)
        lo, hi = int(img.min()), int(img.max())
        if lo < 0 or hi > 255:
            raise InputError(f"{what}: expected grey levels in [0, 255], got [{lo}, {hi}]")
        return img.astype(np.uint8)
    if img.dtype.kind == "f":
        if not np.all(np.isfinite(img)):
            raise InputError(f"{what}: expected finite grey levels, got NaN or infinity")
        lo, hi = float(img.min()), float(img.max())
        if lo < 0 or hi > 255:
            raise InputError(f"{what}: expected grey levels in [0, 255], got [{lo:g}, {hi:g}]")
        if hi <= 1.0:
            raise InputError(
                f"{what}: expected grey levels in [0, 255] (uint8), got floats in [{lo:g}, {hi:g}]"
                " (multiply a [0, 1] image by 255)"
            )
        return np.rint(img).astype(np.uint8)
    raise InputError(
        f"{what}: expected a uint8 (or uint16, float 0..255) image, got dtype {img.dtype}"
    )


def grey_frame(rgb: npt.ArrayLike) -> np.ndarray:
    """``(H, W)`` grey levels of an RGB, RGBA (alpha ignored) or grey frame.

    Raises:
        InputError: for an array that is not an image.
    """
    img = np.asarray(rgb)
    if img.ndim == 3 and img.shape[2] == 4:
        img = img[..., :3]
    if img.ndim == 3 and img.shape[2] == 3:
        return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2GRAY)
    if img.ndim == 2:
        return img
    raise InputError(f"frame: expected an (H, W) or (H, W, 3) image, got shape {img.shape}")


def coverage(grey: np.ndarray, blob: Blob, ring: int = RING_PX) -> tuple[int, int, np.ndarray]:
    """Ink coverage in ``[0, 1]`` of a blob's window (its box grown by ``ring`` pixels).

    The white level is the median of the window's border, the ink level the median of the
    blob's pixels; a pixel's coverage is its darkness between them, kept within ``ring``
    pixels of the blob. Returns ``(x0, y0, coverage)``, the window's top-left pixel.
    """
    H, W = grey.shape
    h, w = blob.mask.shape
    x0, y0 = max(blob.x0 - ring - 1, 0), max(blob.y0 - ring - 1, 0)
    x1, y1 = min(blob.x0 + w + ring + 1, W), min(blob.y0 + h + ring + 1, H)
    win = grey[y0:y1, x0:x1].astype(float)
    inside = np.zeros(win.shape, np.uint8)
    inside[blob.y0 - y0 : blob.y0 - y0 + h, blob.x0 - x0 : blob.x0 - x0 + w] = blob.mask
    border = np.r_[win[0], win[-1], win[1:-1, 0], win[1:-1, -1]]
    g_bg = float(np.median(border))
    g_ink = float(np.median(win[inside.astype(bool)]))
    near = cv2.dilate(inside, np.ones((2 * ring + 1, 2 * ring + 1), np.uint8)).astype(bool)
    span = max(g_bg - g_ink, 1.0)
    return x0, y0, np.clip((g_bg - win) / span, 0.0, 1.0) * near


def centroids(grey: np.ndarray, blobs: list[Blob], how: str = "weighted") -> np.ndarray:
    """``(N, 2)`` dot centroids ``(u, v)`` [pixel]: coverage-weighted or binary."""
    if how == "binary":
        return np.array([b.centroid for b in blobs]).reshape(-1, 2)
    rows = []
    for b in blobs:
        x0, y0, cov = coverage(grey, b)
        v, u = np.mgrid[0 : cov.shape[0], 0 : cov.shape[1]]
        total = cov.sum()
        rows.append([x0 + (cov * u).sum() / total, y0 + (cov * v).sum() / total])
    return np.array(rows).reshape(-1, 2)


def _expected_blobs(
    rgb: npt.ArrayLike,
    config: VisionConfig,
    rng: np.random.Generator | None,
    expected: int,
    what: str,
) -> tuple[np.ndarray, list[Blob]]:
    """Noisy grey frame, ink mask and its components, which must number ``expected``
    (else TargetLost)."""
    grey = noisy_grey(rgb, config, rng)
    mask = threshold(grey, config)
    blobs = components(mask, config.min_area_px)
    if len(blobs) != expected:
        raise TargetLost(f"expected {expected} {what} inside the image, found {len(blobs)}")
    return grey, mask, blobs


def detect_dots(
    rgb: npt.ArrayLike,
    n_dots: int,
    intrinsics: Intrinsics,
    order: int,
    config: VisionConfig,
    rng: np.random.Generator | None = None,
    lens: Calibration | None = None,
) -> Detection:
    """Find ``n_dots`` dark dots; their centroids' discrete moments up to ``order``.

    Centroids are measured in the frame as captured; ``lens`` (a calibrated camera)
    undistorts them (:meth:`legvs.camera.calibration.Calibration.undistort_points`).

    Raises:
        TargetLost: when the number of dots found differs from ``n_dots``.
    """
    rng = rng or np.random.default_rng(0)
    grey, mask, blobs = _expected_blobs(area_resize(rgb, intrinsics), config, rng, n_dots, "dots")
    uv = centroids(grey, blobs, config.centroid)
    if config.centroid_noise_px > 0:
        uv = uv + rng.normal(0.0, config.centroid_noise_px, uv.shape)
    xy = intrinsics.to_normalized(uv) if lens is None else lens.undistort_points(uv)
    return Detection(uv, xy, points_moments(xy, order), mask)


def detect_region(
    rgb: npt.ArrayLike,
    intrinsics: Intrinsics,
    order: int,
    config: VisionConfig,
    rng: np.random.Generator | None = None,
) -> Detection:
    """Find the one dark region; the exact moments of its pixels up to ``order``.

    Raises:
        TargetLost: when no region (or more than one) lies fully inside the image.
    """
    _, mask, (b,) = _expected_blobs(rgb, config, rng, 1, "region")
    h, w = b.mask.shape
    # Integrate over the bounding box only: shift the principal point into the crop.
    m = image_moments(b.mask, intrinsics.crop(b.x0, b.y0, b.x0 + w, b.y0 + h), order)
    uv = b.centroid[None, :]
    return Detection(uv, intrinsics.to_normalized(uv), m, mask)
