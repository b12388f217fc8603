"""A textured scene: any image printed as a planar poster that may overflow the view.

The poster's content enters and leaves the image at its borders as the camera moves, so
plain moments would jump; a scene is measured by weighted photometric moments
(:mod:`legvs.moments.photometric`), whose border weight brings everything to zero at the
image border: they move continuously and their interaction matrix is exact. The same
measurement reads a frame of the arm's camera (MuJoCo draws the poster as a texture) and a
frame of the free-flying camera, which renders the poster exactly by warping it through the
plane's homography (:func:`legvs.targets.poster.warp`): one truth from both simulators.

A frame's intensity is its darkness ``1 - g / 255`` (grey level ``g``): a fixed map of the
frame, so brightness constancy holds and the moments describe the ink, not the paper.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import numpy.typing as npt

from legvs.core.fields import opt
from legvs.errors import InputError, TargetLost
from legvs.moments.geometric import Moments
from legvs.moments.photometric import BorderWeight, weighted_moments
from legvs.moments.planar import fit_homography
from legvs.targets.base import Target, plane_view
from legvs.targets.poster import Poster, warp
from legvs.targets.spec import (
    PoseSpec,
    TargetSpec,
    image_key,
    kind_key,
    plate_margin_key,
    pose_key,
    shape_key,
    width_key,
)

if TYPE_CHECKING:
    import pinocchio as pin

    from legvs.camera.calibration import Calibration
    from legvs.camera.intrinsics import Intrinsics
    from legvs.vision.segment import Detection, VisionConfig

#: The border weight a scene uses unless told otherwise.
DEFAULT_WEIGHT = BorderWeight()
#: Largest texel of the printed level, in pixels at the goal, by default
#: (:meth:`SceneTarget.for_camera`, ``target.texel_pixels``): a finer texture costs the arm's
#: renderer more; a coarser one moves the measurement floor up (``docs/scenes.md``).
TEXEL_PIXELS = 1.5
#: Grey-level spread [per unit grey] under the weight below which a frame shows no
#: texture (the view left the poster: the plate's uniform white).
MIN_SPREAD = 1.0 / 255.0
#: Steepest grey-level step [per unit grey, between neighbouring texels] below which an image
#: has no texture to servo on (an 8-bit image's smallest step is 1/255).
MIN_GRADIENT = 0.5 / 255.0


@dataclass(frozen=True)
class WeightSpec:
    """The border weight of a scene's photometric moments (docs/scenes.md)."""

    band: float = opt(
        0.75,
        "width of the band over which the weight rises from 0 to 1, as a fraction of the "
        "distance from the inset to the centre of the image's smaller side (1: a bump, no "
        "flat interior)",
        check=lambda v: 0 < v <= 1,
        expected="a fraction in (0, 1]",
    )
    inset: float = opt(
        2.0,
        "pixels along the image border where the weight is 0 [pixel]",
        check=lambda v: v >= 0,
        expected="an inset >= 0 px",
    )


@dataclass(frozen=True)
class SceneSpec(TargetSpec):
    """A scene: an image printed as a poster that may overflow the view, measured by
    weighted photometric moments (``shape``: image)."""

    shape: str = shape_key("image", ("image",))
    kind: str = kind_key("scene")
    image: str | None = image_key()
    width: float = width_key()
    weight: WeightSpec = opt(WeightSpec(), "border weight of the photometric moments")
    texel_pixels: float = opt(
        TEXEL_PIXELS,
        "largest texel of the poster level both simulators read, in pixels at the goal: "
        "finer is more accurate, coarser renders faster on the arm",
        check=lambda v: 0.25 <= v <= 8,
        expected="a size in [0.25, 8] pixels",
    )
    plate_margin: float | None = plate_margin_key()
    pose: PoseSpec = pose_key()


def check_texture(darkness: np.ndarray, what: str) -> None:
    """Refuse an image without texture (no grey-level gradient).

    Raises:
        InputError: naming ``what`` (the file and key) and the steepest step found.
    """
    d = np.asarray(darkness, dtype=float)
    step = max(float(np.abs(np.diff(d, axis=0)).max(initial=0.0)),
               float(np.abs(np.diff(d, axis=1)).max(initial=0.0)))  # fmt: skip
    if step < MIN_GRADIENT:
        raise InputError(
            f"{what}: expected an image with texture (grey-level gradients of at least "
            f"{MIN_GRADIENT * 255:g}/255 between neighbouring pixels), got a uniform image "
            f"(steepest step {step * 255:.3g}/255)"
        )


@dataclass(frozen=True, eq=False)
class SceneTarget(Target):
    """A poster, measured by weighted photometric moments.

    Attributes:
        points: The poster's four corners [m] (their images fix the homography).
        poster: The printed image.
        weight: The border weight of the moments.
        camera: The camera a free-flying view renders for (set by :meth:`for_camera`).
        subsamples: Sub-pixels per pixel side of the free-flying render.
        texel_pixels: Largest texel of the level read, in pixels at the goal.
        level: Pyramid level read by the free-flying render and printed as the arm's
            texture (set by :meth:`for_camera`).
    """

    kind: ClassVar[str] = "scene"
    dense: ClassVar[bool] = True
    fills_view: ClassVar[bool] = True
    min_points: ClassVar[int] = 4
    spec_type: ClassVar[type[TargetSpec]] = SceneSpec

    poster: Poster | None = None
    weight: BorderWeight = DEFAULT_WEIGHT
    camera: Intrinsics | None = None
    subsamples: int = 1
    texel_pixels: float = TEXEL_PIXELS
    level: int = 0

    @classmethod
    def of(cls, poster: Poster, weight: BorderWeight | None = None) -> SceneTarget:
        """The scene printing ``poster``."""
        return cls(poster.corners, poster, weight or DEFAULT_WEIGHT)

    @classmethod
    def from_spec(cls, spec: SceneSpec) -> SceneTarget:  # type: ignore[override]
        """``target: {kind: scene, shape: image, image: FILE, width: W, weight: {...}}``."""
        from legvs.moments.raster import load_grey
        from legvs.targets.printing import printed

        what = f"target.image ({spec.image})"
        darkness = printed(1.0 - load_grey(spec.image))
        check_texture(darkness, what)
        w = spec.weight
        scene = cls.of(Poster(darkness, spec.width), BorderWeight(w.band, w.inset))
        return dataclasses.replace(scene, texel_pixels=spec.texel_pixels)

    def for_camera(self, intrinsics: Intrinsics, depth: float) -> SceneTarget:
        """The scene bound to a camera: the free-flying render's frame, and the pyramid level
        both simulators read, whose texel is at most :attr:`texel_pixels` pixels at
        ``depth`` [m] (the goal's)."""
        self.weight.check(intrinsics.width, intrinsics.height)
        sample = self.texel_pixels * depth / intrinsics.py / self.subsamples
        level = self.poster.level_for(sample)  # type: ignore[union-attr]
        return dataclasses.replace(self, camera=intrinsics, level=level)

    def centroid(self) -> np.ndarray:
        """The poster's centre (the goal looks at it)."""
        return self.points.mean(axis=0)

    def supersample(self, pixel: float) -> int:
        """1: a scene's texture is printed at about a pixel per texel at the goal (its
        mipmaps filter it further), and supersampling a frame full of texture costs 3
        times the render time (``docs/scenes.md``)."""
        return 1

    def symmetry_order(self) -> int:
        """1: an image has no symmetry its corners would show."""
        return 1

    def in_view(self, intrinsics: Intrinsics, T_oc: pin.SE3) -> bool:
        """True when the image centre sees the poster from ``T_oc`` (its corners need not
        be in view)."""
        seen = plane_view(intrinsics, T_oc)
        lo, hi = self.extent()
        return seen is not None and bool(np.all((seen[4] > lo) & (seen[4] < hi)))

    def check_view(self, intrinsics: Intrinsics, T_oc: pin.SE3, key: str, goal: bool) -> None:
        """A start whose image centre sees the poster; a goal whose view is all poster (so
        what the weight sees at the goal is the scene, not the plate).

        Raises:
            InputError: ``target.width: expected a poster that covers the view at the goal
                ...``, or ``<key>: expected a pose whose image centre sees the poster ...``.
        """
        if not goal:
            if not self.in_view(intrinsics, T_oc):
                raise InputError(
                    f"{key}: expected a pose whose image centre sees the poster, got camera "
                    f"at {np.round(T_oc.translation, 3).tolist()} m (target frame)"
                )
            return
        seen = plane_view(intrinsics, T_oc)
        lo, hi = self.extent()
        if seen is None:
            raise InputError(f"{key}: expected a goal that looks at the poster, got a view "
                             "that reaches the horizon")  # fmt: skip
        short = float(np.max(np.r_[lo - seen[:4].min(axis=0), seen[:4].max(axis=0) - hi]))
        if short > 0:
            size = hi - lo
            raise InputError(
                f"target.width: expected a poster that covers the camera's view at the goal "
                f"(the view reaches {short:.3f} m beyond its edge), got a poster of "
                f"{size[0]:.3f} x {size[1]:.3f} m"
            )

    def render(self, H_xy: npt.ArrayLike) -> np.ndarray:
        """``(H, W)`` grey levels the bound camera sees through the plane-to-image homography
        ``H_xy`` (``(x, y, 1) ~ H (X, Y, 1)``, normalized; ``[r1 r2 t]`` of the pose): the
        poster warped (:func:`legvs.targets.poster.warp`)."""
        from legvs.targets.printing import PLATE_WHITE

        if self.camera is None:
            raise InputError("target: a scene renders for a camera: call for_camera first")
        H = np.asarray(H_xy, dtype=float)
        d = warp(self.poster, H, self.camera, self.subsamples, self.level)  # type: ignore[arg-type]
        return (PLATE_WHITE * (1.0 - d)).astype(np.float32)

    def moments(self, xy: npt.ArrayLike, order: int) -> Moments:
        """Weighted moments of the view whose corners are seen at ``xy`` (the homography
        they fix, rendered; no noise)."""
        from legvs.vision.config import VisionConfig

        frame = self.render(fit_homography(self.points, xy))
        return self.measure(frame, self.camera, order, VisionConfig()).moments  # type: ignore[arg-type]

    def add_to_scene(self, spec: Any, body: Any, ink_half_thickness: float) -> None:
        """The poster as a texture on a quad at ``z_o = 0``; the plate takes its white."""
        from legvs.targets.printing import PlateTexture, add_texture_quad

        p = self.poster
        D = p.pyramid[self.level]  # type: ignore[union-attr]
        t = p.texel * 2**self.level  # type: ignore[union-attr]
        size = np.array([D.shape[1] * t, D.shape[0] * t])
        tex = PlateTexture(D.astype(float), self.points[0].copy(), size)
        add_texture_quad(spec, body, tex, plate=spec.geom("plate"))

    def measure(
        self,
        rgb: npt.ArrayLike,
        intrinsics: Intrinsics,
        order: int,
        config: VisionConfig,
        rng: np.random.Generator | None = None,
        lens: Calibration | None = None,
    ) -> Detection:
        """Weighted photometric moments of a frame (area-averaged first when supersampled,
        remapped to the ideal pinhole through ``lens``; then the simulated frame noise and
        lighting change of ``config``).

        Raises:
            TargetLost: no texture under the weight (the view left the poster).
        """
        from legvs.vision.dense import area_downsample
        from legvs.vision.segment import Detection, grey_frame

        g = grey_frame(rgb)  # 8-bit grey from RGB (or the grey frame as given)
        k = max(1, g.shape[1] // intrinsics.width)
        if k > 1:
            g = area_downsample(g.astype(np.float32), k)
        if lens is not None:
            g = lens.undistort_image(g.astype(np.float32))
        if config.frame_noise > 0:
            rng = rng or np.random.default_rng(0)
            g = g + rng.normal(0.0, config.frame_noise, g.shape)
        gain, offset = config.lighting
        # the darkness 1 - (gain g + offset) / 255, in one float32 pass (a frame's grey
        # levels carry 8 bits; float32 keeps 24)
        D = np.float32(1.0 - offset / 255.0) - np.float32(gain / 255.0) * g
        if D.dtype != np.float32:
            D = D.astype(np.float32)
        m = weighted_moments(D, intrinsics, max(order, 1), self.weight)
        support = self.weight.support(intrinsics.width, intrinsics.height)
        seen = D[::4, ::4][support[::4, ::4]]  # a sparse grid is enough to see a uniform view
        if not (seen.size and float(np.ptp(seen)) > MIN_SPREAD):
            raise TargetLost("no texture under the weight (the view left the poster)")
        xy = np.array([[m.m[1, 0] / m.m[0, 0], m.m[0, 1] / m.m[0, 0]]])
        uv = intrinsics.to_pixels(xy) if lens is None else lens.distort_points(xy)
        return Detection(uv, xy, m, support)
