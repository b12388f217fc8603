"""How a frame is segmented: the settings of :mod:`legvs.vision.segment` (no OpenCV here,
so that a scenario can name them without loading it)."""

from __future__ import annotations

from dataclasses import dataclass

from legvs.errors import expect

#: Ways of locating a dot: grey-level coverage weights, or thresholded pixels.
CENTROIDS: tuple[str, ...] = ("weighted", "binary")

#: Width of the ring of pixels around a dot included in its weighted centroid [pixel].
RING_PX = 2


@dataclass(frozen=True)
class VisionConfig:
    """Segmentation and noise settings.

    Attributes:
        threshold: Grey level in ``[0, 255]`` below which a pixel is ink, or ``"otsu"``.
        min_area_px: Smallest component kept [pixel].
        frame_noise: Standard deviation of Gaussian noise added to the grey frame [grey levels].
        centroid_noise_px: Standard deviation of Gaussian noise on dot centroids [pixel].
        centroid: Dot centroids ``weighted`` (the default) by each pixel's ink coverage
            (grey level, in the dot and a ring around it): sub-pixel where the frame is
            anti-aliased (printed dots, supersampled renders, real cameras); or ``binary``,
            the mean of the thresholded pixels' centres (the same on aliased geometry).
        lighting: ``(gain, offset)`` applied to the grey levels of every frame of a run but
            not of the goal's: ``g' = gain g + offset`` [grey levels], a lighting change
            between the goal image and the run (simulation; scenes).
    """

    threshold: float | str = 128.0
    min_area_px: int = 4
    frame_noise: float = 0.0
    centroid_noise_px: float = 0.0
    centroid: str = "weighted"
    lighting: tuple[float, float] = (1.0, 0.0)

    def __post_init__(self) -> None:
        if isinstance(self.threshold, str):
            expect(self.threshold == "otsu", "vision.threshold", "0..255 or 'otsu'", self.threshold)
        else:
            expect(0 < self.threshold < 255, "vision.threshold", "0..255 or 'otsu'", self.threshold)
        expect(self.min_area_px >= 1, "vision.min_area_px", "an integer >= 1", self.min_area_px)
        expect(
            self.centroid in CENTROIDS,
            "vision.centroid",
            f"one of {list(CENTROIDS)}",
            self.centroid,
        )
        expect(
            self.frame_noise >= 0,
            "noise.frame_sigma",
            "a standard deviation >= 0",
            self.frame_noise,
        )
        expect(
            len(self.lighting) == 2 and self.lighting[0] > 0,
            "noise.lighting",
            "[gain, offset] with a positive gain",
            self.lighting,
        )
        expect(
            self.centroid_noise_px >= 0,
            "noise.pixel_sigma",
            "a standard deviation >= 0 px",
            self.centroid_noise_px,
        )
