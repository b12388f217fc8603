"""Filled regions: polygons (several components, holes), smooth closed curves, or a printed
binary image; dense moments of the region's interior."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from legvs.core.fields import opt
from legvs.errors import InputError, expect
from legvs.moments.curves import ellipse, fourier_star, superellipse
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.raster import RasterTarget, load_grey
from legvs.targets.dense import DenseTarget, Shape
from legvs.targets.spec import (
    POINT_SHAPES,
    PoseSpec,
    TargetSpec,
    coordinates,
    image_key,
    kind_key,
    length,
    plate_margin_key,
    points_key,
    pose_key,
    shape_key,
    texel_key,
    width_key,
)

#: The shapes of a region: a point set's polygon, then the curves and the printed image.
REGION_SHAPES: tuple[str, ...] = (*POINT_SHAPES, "ellipse", "superellipse", "star", "image")


def _harmonics(v: tuple) -> bool:
    """Orders in [1, 1000], amplitudes within 10, phases within 1e6 rad (False for a value of
    another shape)."""
    try:
        return all(1 <= n <= 1000 and abs(a) <= 10 and abs(p) <= 1e6 for n, a, p in v)
    except (TypeError, ValueError):
        return False


@dataclass(frozen=True)
class ComponentSpec:
    """One component of a region: an outer ring and its holes (vertices [m], any order)."""

    outer: tuple[tuple[float, float], ...] = opt(
        (),
        "[[x, y], ...] outer boundary [m]",
        check=coordinates,
        expected="coordinates within +-100 m",
    )
    holes: tuple[tuple[tuple[float, float], ...], ...] = opt(
        (),
        "[[[x, y], ...], ...] holes [m]",
        check=lambda v: all(coordinates(h) for h in v),
        expected="coordinates within +-100 m",
    )


@dataclass(frozen=True)
class RegionSpec(TargetSpec):
    """A printed region: dense moments of its interior (``shape``: a polygon of the paper's
    point sets, custom ``points`` or ``components``, a curve, or a thresholded image)."""

    shape: str = shape_key("quadrilateral", REGION_SHAPES)
    kind: str = kind_key("region")
    points: tuple[tuple[float, float], ...] | None = points_key("polygon vertices")
    components: tuple[ComponentSpec, ...] | None = opt(
        None,
        "[{outer: [[x, y], ...], holes: [...]}, ...] [m]: polygons with holes (shape custom)",
    )
    semi_axes: tuple[float, float] = opt(
        (0.12, 0.08),
        "semi-axes [m] (shape ellipse, superellipse)",
        check=lambda v: all(length(x) for x in v),
        expected="semi-axes in (0, 100] m",
    )
    exponent: int = opt(
        4,
        "|x/a|^n + |y/b|^n = 1 (shape superellipse)",
        check=lambda v: 2 <= v <= 1000 and v % 2 == 0,
        expected="an even integer in [2, 1000]",
    )
    radius: float = opt(
        0.1, "mean radius [m] (shape star)", check=length, expected="a radius in (0, 100] m"
    )
    harmonics: tuple[tuple[float, float, float], ...] = opt(
        ((3.0, 0.22, 0.0), (2.0, 0.12, 0.5)),
        "[[n, a, phase], ...]: r(t) = radius (1 + sum a cos(n t - phase)) (shape star)",
        check=_harmonics,
        expected="orders n in [1, 1000], amplitudes |a| <= 10, phases |phase| <= 1e6 rad",
    )
    image: str | None = image_key()
    width: float = width_key()
    threshold: float = opt(
        0.5,
        "grey level in (0, 1) below which the image is ink (shape image)",
        check=lambda v: 0 < v < 1,
        expected="a level in (0, 1)",
    )
    texel: float = texel_key()
    plate_margin: float | None = plate_margin_key()
    pose: PoseSpec = pose_key()

    def check(self, path: str) -> None:
        """``components`` only for shape custom, custom ``points`` or ``components`` (not
        both) exactly then, integer harmonic orders."""
        super().check(path)
        if self.components is not None:
            expect(
                self.shape == "custom",
                f"{path}.components",
                "null unless shape is custom",
                "...",
            )
            expect(
                self.points is None,
                f"{path}.points",
                f"null when {path}.components is given",
                self.points,
            )
        self.check_custom_points(path, RegionTarget.min_points, self.components is not None)
        for i, (n, _, _) in enumerate(self.harmonics):
            expect(n == int(n) and n >= 1, f"{path}.harmonics[{i}][0]", "an integer order >= 1", n)


@dataclass(frozen=True)
class RegionTarget(DenseTarget):
    """A black region printed on the plate (its moments are those of its interior).

    ``RegionTarget(vertices)`` is a simple polygon (either orientation);
    ``RegionTarget.of(shape)`` any :data:`~legvs.targets.dense.Shape`.

    Attributes:
        points: Polygon vertices [m] (or the anchors of ``shape``).
    """

    kind: ClassVar[str] = "region"
    spec_type: ClassVar[type[TargetSpec]] = RegionSpec

    def __post_init__(self) -> None:
        if self.shape is None:  # a simple polygon given by its vertices
            # the vertices stay in the caller's order (image points are recorded in it)
            object.__setattr__(self, "shape", simple_polygon(self.points))
        super().__post_init__()

    @classmethod
    def from_spec(cls, spec: RegionSpec) -> RegionTarget:  # type: ignore[override]
        """The region of ``target.shape``: polygon points or components, a curve, an image."""
        return cls.of(region_shape(spec.given_points(), spec), spec.texel)


def region_shape(points: Any, spec: RegionSpec) -> Shape:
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
