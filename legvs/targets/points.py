"""Dots: a set of small discs whose centres give discrete moments ``m_pq = sum x^p y^q``."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import numpy.typing as npt

from legvs.core.fields import opt
from legvs.errors import InputError, expect
from legvs.moments.geometric import Moments, points_moments
from legvs.targets.base import Target
from legvs.targets.spec import (
    POINT_SHAPES,
    PoseSpec,
    TargetSpec,
    kind_key,
    length,
    plate_margin_key,
    points_key,
    pose_key,
    shape_key,
    texel_key,
)

if TYPE_CHECKING:
    from legvs.camera.calibration import Calibration
    from legvs.camera.intrinsics import Intrinsics
    from legvs.targets.printing import PlateTexture
    from legvs.vision.segment import Detection, VisionConfig


@dataclass(frozen=True)
class PointsSpec(TargetSpec):
    """Dots: discrete moments of their centres (``shape``: the paper's point sets or custom
    ``points``)."""

    shape: str = shape_key("quadrilateral", POINT_SHAPES)
    kind: str = kind_key("points")
    points: tuple[tuple[float, float], ...] | None = points_key("dot centres")
    dots: str = opt(
        "printed",
        "how the arm's scene draws dots: printed on the plate's texture (area-filtered "
        "edges, sub-pixel centroids) or as discs of geometry (point-sampled edges, "
        "pixel-quantized centroids)",
        choices=("printed", "geometry"),
    )
    dot_radius: float = opt(
        0.02, "dot radius [m] (mujoco)", check=length, expected="a radius in (0, 100] m"
    )
    texel: float = texel_key()
    plate_margin: float | None = plate_margin_key()
    pose: PoseSpec = pose_key()

    def check(self, path: str) -> None:
        """Custom ``points`` exactly when ``shape`` is custom."""
        super().check(path)
        self.check_custom_points(path, PointsTarget.min_points)


@dataclass(frozen=True)
class PointsTarget(Target):
    """Black dots on the plate; features use the discrete moments of their centres.

    Attributes:
        points: ``(N, 2)`` dot centres [m].
        dot_radius: Radius of the printed (rendered) dots [m].
        printed: How the rendered scene draws them: printed on the plate as a texture
            (the renderer area-filters it: anti-aliased edges that move continuously, whose
            coverage-weighted centroids are sub-pixel) or, False, as black cylinders
            (point-sampled edges: centroids quantized by the pixels).
        texel: Texel of the printed texture [m].
    """

    kind: ClassVar[str] = "points"
    dense: ClassVar[bool] = False
    batched: ClassVar[bool] = True
    spec_type: ClassVar[type[TargetSpec]] = PointsSpec

    dot_radius: float = 0.02
    printed: bool = True
    texel: float = 2.5e-4

    def __post_init__(self) -> None:
        super().__post_init__()
        expect(
            self.dot_radius > 0, "target.dot_radius", "a positive radius in metres", self.dot_radius
        )

    @classmethod
    def from_spec(cls, spec: PointsSpec) -> PointsTarget:  # type: ignore[override]
        """Dots at the points ``target`` gives, of radius ``target.dot_radius``, drawn as
        ``target.dots``."""
        points = np.asarray(spec.given_points(), dtype=float)
        return cls(points, spec.dot_radius, spec.dots == "printed", spec.texel)

    def check(self, renders: bool) -> None:
        """Distinct dots that, drawn (``renders``), do not overlap.

        Raises:
            InputError: ``target.dot_radius: expected dots that do not overlap ...``.
        """
        super().check(renders)
        i, j, d = self.closest_pair
        if renders and 2 * self.dot_radius >= d:
            raise InputError(
                f"target.dot_radius: expected dots that do not overlap (a radius below half "
                f"the closest distance, {d / 2:.4g} m, between points {i} and {j}), got "
                f"{self.dot_radius:g}"
            )

    def moments(self, xy: npt.ArrayLike, order: int) -> Moments:
        """Discrete moments of the dot centres seen at ``xy``."""
        return points_moments(xy, order)

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = super().extent()
        return lo - self.dot_radius, hi + self.dot_radius

    @functools.cached_property
    def texture(self) -> PlateTexture:
        """The dots printed as a texture: each a 512-gon (chord sag 2e-5 of the radius)
        rasterized by its exact coverage (:func:`legvs.targets.printing.rasterize`)."""
        from legvs.moments.multipolygon import MultiPolygon
        from legvs.targets.printing import rasterize

        a = np.linspace(0.0, 2.0 * np.pi, 512, endpoint=False)
        circle = self.dot_radius * np.c_[np.cos(a), np.sin(a)]
        return rasterize(MultiPolygon.from_rings([p + circle for p in self.points]), self.texel)

    def add_to_scene(self, spec: Any, body: Any, ink_half_thickness: float) -> None:
        """The dots printed on a textured quad (:attr:`printed`), or one thin black cylinder
        per dot."""
        from legvs.core.mj import mujoco

        if self.printed:
            from legvs.targets.printing import add_texture_quad

            add_texture_quad(spec, body, self.texture, plate=spec.geom("plate"))
            return
        h = ink_half_thickness
        for k, (x, y) in enumerate(self.points):
            body.add_geom(
                name=f"dot{k}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                material="ink",
                pos=[x, y, h],
                size=[self.dot_radius, h, 0],
                contype=0,
                conaffinity=0,
            )

    def measure(
        self,
        rgb: npt.ArrayLike,
        intrinsics: Intrinsics,
        order: int,
        config: VisionConfig,
        rng: np.random.Generator | None = None,
        lens: Calibration | None = None,
    ) -> Detection:
        """Segment the dots and take the discrete moments of their sub-pixel centroids
        (undistorted through ``lens``: centroids are measured in the frame as captured)."""
        from legvs.vision.segment import detect_dots

        return detect_dots(rgb, len(self.points), intrinsics, order, config, rng, lens)
