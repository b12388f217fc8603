"""A printed grey-level image: photometric moments, the ink's darkness as weights.

No threshold and no segmentation: a texel of grey level ``g`` in ``[0, 1]`` (white = 1)
weighs ``1 - g``, the plate's uniform white is the zero level, and the moments are those of
the weight density (``reports/dense-targets.md``). A photograph's exact moments are summed
along its grid lines (:meth:`~legvs.moments.raster.RasterTarget.view_moments`): one
compiled pass over the grid's vertices, whatever the number of grey-level steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from legvs.moments.raster import RasterTarget, load_grey
from legvs.targets.dense import DenseTarget
from legvs.targets.spec import (
    PoseSpec,
    TargetSpec,
    image_key,
    kind_key,
    plate_margin_key,
    pose_key,
    shape_key,
    texel_key,
    width_key,
)


@dataclass(frozen=True)
class TextureSpec(TargetSpec):
    """A printed grey-level image: photometric moments, the ink's darkness as weights
    (``shape``: image)."""

    shape: str = shape_key("image", ("image",))
    kind: str = kind_key("texture")
    image: str | None = image_key()
    width: float = width_key()
    texel: float = texel_key()
    plate_margin: float | None = plate_margin_key()
    pose: PoseSpec = pose_key()


@dataclass(frozen=True)
class TextureTarget(DenseTarget):
    """A grey-level image printed on the plate (``TextureTarget.of(RasterTarget.texture(...))``).

    Attributes:
        points: The printed image's four corners [m].
    """

    kind: ClassVar[str] = "texture"
    spec_type: ClassVar[type[TargetSpec]] = TextureSpec

    @classmethod
    def from_spec(cls, spec: TextureSpec) -> TextureTarget:  # type: ignore[override]
        """``target: {shape: image, kind: texture, image: FILE, width: W}``."""
        return cls.of(RasterTarget.texture(load_grey(spec.image), spec.width), spec.texel)
