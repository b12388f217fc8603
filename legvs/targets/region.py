"""Filled regions: polygons (several components, holes), smooth closed curves, or a printed
binary image; dense moments of the region's interior."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from legvs.errors import InputError
from legvs.moments.curves import ellipse, fourier_star, superellipse
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.raster import RasterTarget, load_grey
from legvs.targets.dense import DenseTarget, Shape


@dataclass(frozen=True)
class RegionTarget(DenseTarget):
    """A black region printed on the plate (its moments are those of its interior).

    ``RegionTarget(vertices)`` is a simple polygon (either orientation);
    ``RegionTarget.of(shape)`` any :data:`~legvs.targets.dense.Shape`.

    Attributes:
        points: Polygon vertices [m] (or the anchors of ``shape``).
    """

    kind: ClassVar[str] = "region"

    def __post_init__(self) -> None:
        if self.shape is None:  # a simple polygon given by its vertices
            # the vertices stay in the caller's order (image points are recorded in it)
            object.__setattr__(self, "shape", simple_polygon(self.points))
        super().__post_init__()

    @classmethod
    def from_spec(cls, points: Any, spec: Any) -> RegionTarget:
        """The region of ``target.shape``: polygon points or components, a curve, an image."""
        return cls.of(region_shape(points, spec), spec.texel)


def region_shape(points: Any, spec: Any) -> Shape:
    """The shape a scenario's ``target`` section describes (see ``docs/scenarios.md``).

    Raises:
        InputError: naming the key (``target.components[0].holes[1]``, ``target.image``...).
    """
    shape = spec.shape
    if shape == "ellipse":
        return ellipse(*spec.semi_axes, name="target.semi_axes")
    if shape == "superellipse":
        return superellipse(*spec.semi_axes, spec.exponent, name="target")
    if shape == "star":
        harmonics = [(int(n), float(a), float(phi)) for n, a, phi in spec.harmonics]
        curve = fourier_star(spec.radius, harmonics, name="target")
        curve.check_simple()
        return curve
    if shape == "image":
        return RasterTarget.binary(load_grey(spec.image), spec.width, spec.threshold)
    if spec.components is not None:
        rings = [(c.outer, list(c.holes)) for c in spec.components]
        return MultiPolygon.from_rings(rings, "target")
    if points is None:
        raise InputError(f"target.shape: expected a region shape, got {shape!r}")
    return simple_polygon(points)


def simple_polygon(points: Any, key: str = "target.points") -> MultiPolygon:
    """One simple polygon from its vertices (either orientation).

    Raises:
        InputError: ``target.points: expected a simple polygon, got ...``.
    """
    try:
        return MultiPolygon.from_rings(np.asarray(points, dtype=float), "ring")
    except InputError as exc:
        detail = str(exc).split(": expected ", 1)[-1].removeprefix("a simple ring, ")
        raise InputError(f"{key}: expected a simple polygon, {detail}") from None
