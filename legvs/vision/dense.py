"""Grey-level (photometric) moments of a dense target in a rendered or real frame.

No threshold decides which pixel is target: every pixel of the target's neighbourhood
weighs its darkness relative to the plate's white level ``G``,

    w_ij = (G - I_ij) / G,        m_pq = sum_ij w_ij ∫_pixel x^p y^q dx dy,

integrated exactly over each pixel's footprint in normalized coordinates
(:func:`legvs.moments.image_moments`). For a target drawn as a texture (area-filtered by the
renderer, :mod:`legvs.targets.printing`) ``w`` is each pixel's mean darkness (its ink coverage
for a black-and-white target), so the moments move continuously with the camera. The
neighbourhood is the bounding box of the dark components (darker than ``detect_level``
of the white once blurred, not cut by the image border), grown by ``margin_px``; ``G``
is the median of that box's border ring (plate white). Frames can be rendered ``k``
times larger and area-averaged (``cv2.INTER_AREA``) to ``W x H``
(:func:`area_downsample`): the renderer's texture filter then acts on ``k x k``
sub-pixels and the mean over them is the pixel's coverage. Costs and accuracy:
``reports/dense-targets.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import TargetLost, expect
from legvs.moments.geometric import Moments, image_moments
from legvs.vision.segment import grey_frame

#: Side of the box blur of the dark-pixel test [pixel] (the moments use the frame itself).
BLUR_PX = 5


@dataclass(frozen=True)
class DenseConfig:
    """Settings of grey-level moments.

    Attributes:
        supersample: Frames rendered this many times larger, area-averaged to the camera's
            resolution (1 = none).
        margin_px: Border added around the target's dark pixels [pixel].
        detect_level: Darkness (fraction of the white) above which a pixel of the frame
            blurred by a 5x5 box is target, for the neighbourhood only (the moments use
            every pixel's weight): low, so that faint grey ink lies inside the window.
        min_area_px: Smallest dark component that counts [pixel] (noise specks do not).
        frame_noise: Standard deviation of Gaussian noise added to the grey frame (at the
            camera's resolution) [grey levels].
    """

    supersample: int = 2
    margin_px: int = 4
    detect_level: float = 0.02
    min_area_px: int = 20
    frame_noise: float = 0.0

    def __post_init__(self) -> None:
        expect(
            isinstance(self.supersample, int) and 1 <= self.supersample <= 4,
            "vision.supersample",
            "an integer in 1..4",
            self.supersample,
        )
        expect(self.margin_px >= 1, "vision.margin_px", "an integer >= 1", self.margin_px)
        expect(
            0 < self.detect_level < 1, "vision.detect_level", "a level in (0, 1)", self.detect_level
        )
        expect(
            self.frame_noise >= 0,
            "noise.frame_sigma",
            "a standard deviation >= 0",
            self.frame_noise,
        )


@dataclass(frozen=True)
class DenseDetection:
    """Grey-level moments of the target in one frame.

    Attributes:
        moments: Weighted moments (normalized coordinates, ``kind="region"``).
        window: ``(u0, v0, u1, v1)`` the neighbourhood used, pixel columns/rows ``[u0, u1)``.
        white: Plate white level ``G`` [grey levels].
    """

    moments: Moments
    window: tuple[int, int, int, int]
    white: float


def grey_levels(rgb: npt.ArrayLike) -> np.ndarray:
    """``(H, W)`` float32 grey levels of an RGB (or grey) frame
    (:func:`legvs.vision.segment.grey_frame`).

    ``cv2.cvtColor`` on the uint8 frame (cheaper than on float32): for the grey plate and
    ink (``R = G = B``) the weights sum to 1, so the grey level is the channel value, exact.
    """
    return grey_frame(rgb).astype(np.float32)


def area_downsample(grey: np.ndarray, k: int) -> np.ndarray:
    """Mean of each ``k x k`` block (``cv2.INTER_AREA`` on float32): ``(H/k, W/k)``."""
    if k == 1:
        return grey
    H, W = grey.shape
    return cv2.resize(grey, (W // k, H // k), interpolation=cv2.INTER_AREA)


def dense_moments(
    grey: npt.ArrayLike,
    intrinsics: Intrinsics,
    order: int,
    config: DenseConfig | None = None,
    rng: np.random.Generator | None = None,
    white0: float | None = None,
) -> DenseDetection:
    """Grey-level moments of the dark target on a white plate in a grey frame.

    Args:
        grey: ``(H, W)`` grey levels at the camera's resolution (:func:`grey_levels`, after
            :func:`area_downsample` for supersampled frames).
        intrinsics: Camera intrinsics (``H x W``).
        order: Highest total order.
        config: Settings.
        rng: Generator of the frame noise.
        white0: Plate white of the dark test [grey levels]; None: the frame's median (the
            plate fills most of the view). A region of interest passes its border's white,
            since the target may fill most of it.

    Raises:
        TargetLost: no dark pixel, or the neighbourhood reaches the image border.
    """
    config = config or DenseConfig()
    g = np.asarray(grey, dtype=np.float32)
    if config.frame_noise > 0:
        rng = rng or np.random.default_rng(0)
        g = g + rng.normal(0.0, config.frame_noise, g.shape).astype(np.float32)
    H, W = g.shape
    if white0 is None:
        white0 = float(np.median(g[::8, ::8]))  # the plate fills most of the view
    smooth = cv2.blur(g, (BLUR_PX, BLUR_PX))  # noise / 5: a low level finds faint ink, not noise
    dark = (smooth < (1.0 - config.detect_level) * white0).astype(np.uint8)
    contours, _ = cv2.findContours(dark, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    boxes = [cv2.boundingRect(c) for c in contours if cv2.contourArea(c) >= config.min_area_px]
    # dark things cut by the image border are not the target (e.g. the arm's pedestal)
    boxes = np.array(
        [b for b in boxes if b[0] > 0 and b[1] > 0 and b[0] + b[2] < W and b[1] + b[3] < H]
    )
    if len(boxes) == 0:
        raise TargetLost("no dark target inside the frame")
    k = config.margin_px
    u0, v0 = boxes[:, 0].min() - k, boxes[:, 1].min() - k
    u1, v1 = (boxes[:, 0] + boxes[:, 2]).max() + k, (boxes[:, 1] + boxes[:, 3]).max() + k
    if u0 < 0 or v0 < 0 or u1 > W or v1 > H:
        raise TargetLost("target (with its margin) touches the image border")
    win = g[v0:v1, u0:u1]
    ring = np.concatenate([win[0], win[-1], win[1:-1, 0], win[1:-1, -1]])
    white = float(np.median(ring))
    weights = (white - win) / white
    crop = intrinsics.crop(u0, v0, u1, v1)
    return DenseDetection(image_moments(weights, crop, order), (u0, v0, u1, v1), white)
