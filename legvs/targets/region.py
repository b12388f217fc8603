"""A filled polygon: dense moments of its interior (Green's theorem)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import numpy.typing as npt

from legvs.moments.geometric import Moments, polygon_moments
from legvs.targets.base import Target

if TYPE_CHECKING:
    from legvs.camera import Intrinsics
    from legvs.vision import Detection, VisionConfig


@dataclass(frozen=True)
class RegionTarget(Target):
    """A black simple polygon on the plate (vertices in either orientation).

    Attributes:
        points: ``(N, 2)`` polygon vertices [m], not closed, N >= 3.
    """

    kind: ClassVar[str] = "region"
    dense: ClassVar[bool] = True
    min_points: ClassVar[int] = 3

    def moments(self, xy: npt.ArrayLike, order: int) -> Moments:
        """Moments of the polygon's interior (a straight edge projects to a straight edge)."""
        return polygon_moments(xy, order)

    def add_to_scene(self, spec: Any, body: Any, ink_half_thickness: float) -> None:
        """One thin prism per ear-clipping triangle (convex, so MuJoCo's convex-hull meshes
        are exact)."""
        import mujoco

        from legvs.geometry import triangulate_polygon

        pts = self.points
        top = 2 * ink_half_thickness
        for k, tri in enumerate(triangulate_polygon(pts)):
            v = np.vstack([np.c_[pts[tri], np.zeros(3)], np.c_[pts[tri], np.full(3, top)]])
            spec.add_mesh(name=f"region{k}", uservert=v.ravel().tolist())
            body.add_geom(
                name=f"region{k}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"region{k}",
                material="ink",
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
    ) -> Detection:
        """Segment the one dark region and integrate its pixels' moments exactly."""
        from legvs.vision import detect_region

        return detect_region(rgb, intrinsics, order, config, rng)
