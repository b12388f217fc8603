"""A printed grey-level image: photometric moments, the ink's darkness as weights.

No threshold and no segmentation: a texel of grey level ``g`` in ``[0, 1]`` (white = 1)
weighs ``1 - g``, the plate's uniform white is the zero level, and the moments are those of
the weight density (``reports/dense-targets.md``). A photograph's exact moments are summed
along its grid lines (:meth:`~legvs.moments.raster.RasterTarget.view_moments`): one
compiled pass over the grid's vertices, whatever the number of grey-level steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from legvs.errors import InputError
from legvs.moments.raster import RasterTarget, load_grey
from legvs.targets.dense import DenseTarget


@dataclass(frozen=True)
class TextureTarget(DenseTarget):
    """A grey-level image printed on the plate (``TextureTarget.of(RasterTarget.texture(...))``).

    Attributes:
        points: The printed image's four corners [m].
    """

    kind: ClassVar[str] = "texture"

    @classmethod
    def from_spec(cls, points: Any, spec: Any) -> TextureTarget:
        """``target: {shape: image, kind: texture, image: FILE, width: W}``."""
        if spec.shape != "image":
            raise InputError(f"target.shape: expected image for kind texture, got {spec.shape!r}")
        return cls.of(RasterTarget.texture(load_grey(spec.image), spec.width), spec.texel)
