"""Printed dense targets: drawn as a texture on the plate, measured by grey-level weights.

A dense kind holds a planar shape (:class:`~legvs.moments.multipolygon.MultiPolygon`,
:class:`~legvs.moments.curves.ClosedCurve` or :class:`~legvs.moments.raster.RasterTarget`)
with exact moments from any view. Its :attr:`~legvs.targets.Target.points` are anchors:
the polygon vertices (their images give the moments exactly, edges project to edges), or
four or more points of a curve or of the printed image, whose images fix the homography
of the plane (:func:`~legvs.moments.planar.fit_homography`), from which the moments
follow exactly.

In MuJoCo the shape is printed as a texture on the plate (:mod:`legvs.targets.printing`: the
renderer area-filters it, so its edges move continuously under sub-pixel motion), and a
frame is measured by grey-level moments (:mod:`legvs.vision.dense`), optionally rendered
``k`` times larger and area-averaged. The choice and its accuracy: ``reports/dense-targets.md``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import numpy.typing as npt

from legvs.errors import InputError
from legvs.moments.curves import ClosedCurve
from legvs.moments.geometric import Moments, edge_moments, polygon_moments, triangle_mask
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.planar import fit_homography
from legvs.moments.raster import RasterTarget
from legvs.targets.base import Target

if TYPE_CHECKING:
    from legvs.camera.calibration import Calibration
    from legvs.camera.intrinsics import Intrinsics
    from legvs.targets.printing import PlateTexture
    from legvs.vision.segment import Detection, VisionConfig

Shape = MultiPolygon | ClosedCurve | RasterTarget

#: Anchor points sampled on a curve (their images fix the homography; a view check uses them).
CURVE_ANCHORS = 64


def anchors(shape: Shape) -> np.ndarray:
    """The anchor points of a shape [m] (see the module docstring)."""
    if isinstance(shape, MultiPolygon):
        return shape.start.copy()
    if isinstance(shape, ClosedCurve):
        return shape.polygon(CURVE_ANCHORS)
    w, h = shape.width / 2, shape.height / 2
    return np.array([[-w, -h], [w, -h], [w, h], [-w, h]])


@dataclass(frozen=True)
class DenseTarget(Target):
    """Base of the printed kinds (``region``, ``texture``).

    Attributes:
        points: Anchor points [m] (:func:`anchors` of ``shape``).
        shape: The planar shape and its exact moments.
        texel: Side of the printed texture's texels [m].
    """

    dense: ClassVar[bool] = True
    min_points: ClassVar[int] = 3

    shape: Shape | None = None
    texel: float = 2.5e-4

    @classmethod
    def of(cls, shape: Shape, texel: float = 2.5e-4) -> DenseTarget:
        """The target printing ``shape``."""
        return cls(anchors(shape), shape, texel)

    @functools.cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray]:
        """For a multi-polygon: indices in ``points`` of each directed edge's two vertices
        (``points`` may be in the caller's order, the edges are oriented region-left)."""
        index = {tuple(p): i for i, p in enumerate(self.points)}
        s = self.shape
        start = [index[tuple(p)] for p in s.start]  # type: ignore[union-attr]
        end = [index[tuple(p)] for p in s.end]  # type: ignore[union-attr]
        return np.array(start), np.array(end)

    def moments(self, xy: npt.ArrayLike, order: int) -> Moments:
        """Exact moments of the printed shape whose anchors are seen at ``xy``."""
        xy = np.asarray(xy, dtype=float)
        s = self.shape
        if isinstance(s, MultiPolygon):
            i, j = self._edges
            if len(s.components) == 1 and not s.components[0].holes:
                # one simple polygon: Steger's closed form, as before multi-polygons existed
                return polygon_moments(xy, order)
            m = edge_moments(xy[i], xy[j], order)
        else:
            H = fit_homography(self.points, xy)
            if isinstance(s, ClosedCurve):
                return Moments(s._moments(H, order), "region")
            return Moments(s.view_moments(H, order), "region")
        return Moments(np.where(triangle_mask(order), m * np.sign(m[0, 0]), 0.0), "region")

    @functools.cached_property
    def ink_outline(self) -> np.ndarray:
        """``(N, 2)`` plane points [m] whose convex hull holds all the ink.

        The polygon vertices, 256 points of a curve (chord sag 7.5e-5 of its radius), or the
        corners of the bounding box of an image's ink (its jump edges). Their images bound
        the window a measurement of the frame uses (:mod:`legvs.sim.frame_noise`).
        """
        s = self.shape
        if isinstance(s, MultiPolygon):
            return s.start.copy()
        if isinstance(s, ClosedCurve):
            return s.polygon(256)
        ends = np.concatenate([s.start, s.end])  # type: ignore[union-attr]
        (x0, y0), (x1, y1) = ends.min(axis=0), ends.max(axis=0)
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])

    @functools.cached_property
    def texture(self) -> PlateTexture:
        """The printed texture (rasterized once)."""
        from legvs.targets.printing import rasterize

        return rasterize(self.shape, self.texel)  # type: ignore[arg-type]

    def supersample(self, pixel: float) -> int:
        """2 for polygons, curves and coarse images (their area-filtered edges need a few
        sub-pixels to be measured by grey levels); for an image whose texels are finer than
        ``1.25 pixel / 2``, the power of two (at most 4) that brings a sub-pixel down to
        about a texel: finer texels alias at 2x (the letter of ``image_region.yaml``)."""
        s = self.shape
        if not isinstance(s, RasterTarget):
            return 2
        texel = s.width / s.weights.shape[1]
        need = pixel / (1.25 * texel)
        return int(min(4, max(2, 2 ** int(np.ceil(np.log2(max(need, 1.0)))))))

    def symmetry_order(self) -> int:
        """That of the anchors for polygons and curves; 1 for an image (its corners are
        symmetric, its content in general not)."""
        return 1 if isinstance(self.shape, RasterTarget) else super().symmetry_order()

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        t = self.texture
        return t.lo.copy(), t.lo + t.size

    def check(self, renders: bool) -> None:
        """Distinct anchors that, four or more, make a polygon whose edges do not cross.

        Raises:
            InputError: ``target.points: expected a simple polygon (edges that do not
                cross), ...``.
        """
        super().check(renders)
        if len(self.points) >= 4:
            edges = crossing_edges(self.points)
            if edges is not None:
                raise InputError(
                    f"target.points: expected a simple polygon (edges that do not cross), "
                    f"got edges {edges[0]} and {edges[1]} crossing"
                )

    def check_plate(self, margin: float, needed: float) -> None:
        """The plate all around the target in the goal view: the grey-level measurement
        takes a dark edge inside the frame for ink, and the goal is taught from that view.
        (Elsewhere a plate edge that reaches the image border is left out.)

        Raises:
            InputError: ``target.plate_margin`` below what the goal view needs.
        """
        if margin < needed - 1e-9:
            raise InputError(
                f"target.plate_margin: expected at least {needed:.3f} m (the plate must fill "
                f"the camera's view at the goal for a dense target), got {margin:g} (leave "
                "the key out to size the plate to the goal and start views)"
            )

    def add_to_scene(self, spec: Any, body: Any, ink_half_thickness: float) -> None:
        """The texture on a quad at ``z_o = 0``; the plate takes the same emissive white."""
        from legvs.targets.printing import add_texture_quad

        add_texture_quad(spec, body, self.texture, plate=spec.geom("plate"))

    def measure(
        self,
        rgb: npt.ArrayLike,
        intrinsics: Intrinsics,
        order: int,
        config: VisionConfig,
        rng: np.random.Generator | None = None,
        lens: Calibration | None = None,
        white0: float | None = None,
    ) -> Detection:
        """Grey-level moments of the frame (rendered ``k`` times larger when supersampled);
        ``lens`` remaps it to the ideal pinhole first (a calibrated camera), ``white0`` is the
        plate white of the dark test when known (:func:`dense_moments`)."""
        from legvs.vision.dense import DenseConfig, area_downsample, dense_moments, grey_levels
        from legvs.vision.segment import Detection

        img = np.asarray(rgb)
        k = max(1, img.shape[1] // intrinsics.width)
        grey = area_downsample(grey_levels(img), k)
        if lens is not None:
            grey = lens.undistort_image(grey)
        det = dense_moments(
            grey,
            intrinsics,
            order,
            DenseConfig(supersample=k, frame_noise=config.frame_noise),
            rng,
            white0,
        )
        m = det.moments.m
        xy = np.array([[m[1, 0] / m[0, 0], m[0, 1] / m[0, 0]]])
        u0, v0, u1, v1 = det.window
        mask = np.zeros(grey.shape, bool)
        mask[v0:v1, u0:u1] = True
        uv = intrinsics.to_pixels(xy) if lens is None else lens.distort_points(xy)
        return Detection(uv, xy, det.moments, mask)


def crossing_edges(v: npt.ArrayLike) -> tuple[int, int] | None:
    """Two non-adjacent edges of the closed polygon ``v`` (``(N, 2)``) that intersect, or
    None."""
    v = np.asarray(v, dtype=float)
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)  # edge k: a[k] -> b[k]

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))  # fmt: skip

    for i in range(n):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]  # edge n-1 shares vertex 0 with edge 0
        if not len(j):
            continue
        o1 = orient(a[i], b[i], a[j])
        o2 = orient(a[i], b[i], b[j])
        o3 = orient(a[j], b[j], a[i])
        o4 = orient(a[j], b[j], b[i])
        collinear = (o1 == 0) & (o2 == 0)  # then they meet only if their ranges overlap
        lo_i, hi_i = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
        lo_j, hi_j = np.minimum(a[j], b[j]), np.maximum(a[j], b[j])
        overlap = np.all((lo_j <= hi_i) & (lo_i <= hi_j), axis=1)
        hit = np.where(collinear, overlap, (o1 * o2 <= 0) & (o3 * o4 <= 0))
        if np.any(hit):
            return i, int(j[np.argmax(hit)])
    return None
