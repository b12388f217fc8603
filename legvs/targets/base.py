"""The target-kind contract: one type per kind of planar target.

A target lies on the plane ``z = 0`` of its object frame ``o`` (lengths in metres); the
camera looks at it from ``z < 0``. A kind knows everything the pipeline asks of a target:

* which moments it gives (:attr:`Target.dense`: integrals over a region, or sums over points);
* its exact moments from the images of its :attr:`~Target.points` (the free-flying camera
  projects those points and calls :meth:`~Target.moments`; the tests use it as ground truth);
* how it is drawn in the MuJoCo scene (:meth:`~Target.add_to_scene`);
* how it is measured in a frame (:meth:`~Target.measure`: segmentation, weights, ...).

Adding a kind means one module in ``legvs/targets/`` with a subclass and its scenario keys
(a :class:`~legvs.targets.spec.TargetSpec` subclass, :attr:`Target.spec_type`), and one line
in :data:`legvs.targets.TARGET_KINDS` (``docs/architecture.md``).
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import numpy.typing as npt

from legvs.errors import InputError, expect
from legvs.moments.geometric import Moments
from legvs.targets.spec import TargetSpec

if TYPE_CHECKING:
    import pinocchio as pin

    from legvs.camera.calibration import Calibration
    from legvs.camera.intrinsics import Intrinsics
    from legvs.vision.segment import Detection, VisionConfig


@dataclass(frozen=True)
class Target(ABC):
    """A planar target on the plane ``z = 0`` of its frame (subclasses: one per kind).

    Attributes:
        points: ``(N, 2)`` points that define the target in its frame [m] (dot centres,
            polygon vertices, ...). Their images are what the free-flying camera projects,
            what the view checks test, and what runs record as image points.
    """

    #: Registry name of the kind (scenario ``target.kind``).
    kind: ClassVar[str]
    #: True when the kind gives dense (region) moments, False for discrete sums.
    dense: ClassVar[bool]
    #: The kind's scenario keys: a :class:`~legvs.targets.spec.TargetSpec` subclass declared
    #: next to it (the schema reads ``target`` as the spec of the kind it names).
    spec_type: ClassVar[type[TargetSpec]]
    #: Fewest points the kind needs.
    min_points: ClassVar[int] = 1
    #: True for a kind that may overflow the view (a scene): the free-flying camera renders
    #: and measures it (``render(xy)``, :meth:`measure`) instead of calling
    #: :meth:`moments`, and its points need not be in view.
    fills_view: ClassVar[bool] = False
    #: True for a kind whose moments are the power sums of its projected points
    #: (:func:`~legvs.moments.geometric.points_moments`): the batched free-flying loop
    #: (:mod:`legvs.loop.batched`) computes those in its compiled loop.
    batched: ClassVar[bool] = False

    points: np.ndarray

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        expect(
            pts.ndim == 2 and pts.shape[1:] == (2,) and len(pts) >= self.min_points,
            "target.points",
            f"an (N, 2) array of finite [x, y] with N >= {self.min_points}",
            pts.shape,
        )
        expect(bool(np.isfinite(pts).all()), "target.points", "finite coordinates", pts.tolist())
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)

    @functools.cached_property
    def points_3d(self) -> np.ndarray:
        """``(N, 3)`` points in the target frame (read-only, computed once)."""
        p = np.c_[self.points, np.zeros(len(self.points))]
        p.flags.writeable = False
        return p

    @classmethod
    def from_spec(cls, spec: TargetSpec) -> Target:
        """The target a scenario's ``target`` section describes (its kind's keys, an
        instance of :attr:`spec_type`); default: the points it gives
        (:meth:`~legvs.targets.spec.TargetSpec.given_points`)."""
        return cls(np.asarray(spec.given_points(), dtype=float))

    @abstractmethod
    def moments(self, xy: npt.ArrayLike, order: int) -> Moments:
        """Exact moments of the target whose :attr:`points` are seen at ``xy``.

        Args:
            xy: ``(N, 2)`` normalized image coordinates of :attr:`points`.
            order: Highest total order ``p + q``.
        """

    def centroid(self) -> np.ndarray:
        """``(2,)`` centre of gravity in the target frame [m] (of the kind's own moments)."""
        m = self.moments(self.points, 1).m
        return np.array([m[1, 0], m[0, 1]]) / m[0, 0]

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box ``(lo, hi)`` of everything drawn, in the target frame [m]."""
        return self.points.min(axis=0), self.points.max(axis=0)

    def symmetry_order(self) -> int:
        """Largest ``k`` such that turning the target by ``2 pi / k`` about its centroid
        leaves its image unchanged (1: none); default: that of :attr:`points`
        (:func:`symmetry_order`). The goal poses a run may end at."""
        return symmetry_order(self.points)

    def for_camera(self, intrinsics: Intrinsics, depth: float) -> Target:
        """The target bound to the camera that will see it from about ``depth`` [m] (the
        goal's); default: itself. A scene renders its free-flying views for it."""
        return self

    def supersample(self, pixel: float) -> int:
        """How many times larger a renderer must draw this target for its measurement to
        resolve its finest printed detail, when one camera pixel covers ``pixel`` [m] of it
        (at the goal). A kind whose print the renderer area-filters needs none: 1.
        """
        return 1

    # -- the checks before a run (legvs.runs.preflight calls them; legvs validate too) --
    @functools.cached_property
    def closest_pair(self) -> tuple[int, int, float]:
        """Indices and distance [m] of the two closest :attr:`points` (``inf`` for one)."""
        return closest_pair(self.points)

    def check(self, renders: bool) -> None:
        """Refuse a target no run can use: repeated points; a kind adds its own (dots that
        overlap once drawn, polygon edges that cross).

        Args:
            renders: Whether the backend draws the target (a render shows what overlaps).

        Raises:
            InputError: naming the key, ``target.points: expected distinct points, ...``.
        """
        i, j, d = self.closest_pair
        if d < 1e-9:
            raise InputError(
                f"target.points: expected distinct points, got point {j} equal to point {i} "
                f"({self.points[i].tolist()})"
            )

    def in_view(self, intrinsics: Intrinsics, T_oc: pin.SE3) -> bool:
        """True when the camera at ``T_oc`` (target frame) sees the target as its
        measurement needs it; default: every point in front of the camera and in the image."""
        from legvs.core.geometry import project, transform_points

        p = transform_points(T_oc.inverse(), self.points_3d)
        return bool(np.all(p[:, 2] > 1e-3)) and intrinsics.in_view(project(p))

    def check_view(self, intrinsics: Intrinsics, T_oc: pin.SE3, key: str, goal: bool) -> None:
        """Refuse a goal (``goal``) or start pose ``T_oc`` (target frame) the camera cannot
        servo from: default, one that does not see the target (:meth:`in_view`).

        Args:
            key: The scenario key that placed the pose (``desired``, ``start``).

        Raises:
            InputError: ``<key>: expected a pose with the whole target in view, got ...``.
        """
        if not self.in_view(intrinsics, T_oc):
            raise InputError(
                f"{key}: expected a pose with the whole target in view, got camera at "
                f"{np.round(T_oc.translation, 3).tolist()} m (target frame)"
            )

    def check_plate(self, margin: float, needed: float) -> None:  # noqa: B027 (optional)
        """Refuse a plate margin set smaller than the goal view needs, for a kind whose
        measurement would see the plate's edge (default: none would).

        Args:
            margin: The plate margin set [m] (``target.plate_margin``).
            needed: The margin that covers the goal view [m]
                (:func:`legvs.runs.preflight.plate_margin_needed`).
        """

    @abstractmethod
    def add_to_scene(self, spec: Any, body: Any, ink_half_thickness: float) -> None:
        """Draw the target on the plate: geoms (and meshes, textures) of ``body``.

        Args:
            spec: The scene's ``mujoco.MjSpec`` (for meshes and textures).
            body: The target body (``mujoco.MjsBody``); ``z_o = 0`` is the ink's top face.
            ink_half_thickness: Half-thickness of the ink geoms [m].
        """

    @abstractmethod
    def measure(
        self,
        rgb: npt.ArrayLike,
        intrinsics: Intrinsics,
        order: int,
        config: VisionConfig,
        rng: np.random.Generator | None = None,
        lens: Calibration | None = None,
    ) -> Detection:
        """Find the target in a frame and return its measured moments up to ``order``.

        This is the one measurement of a frame: the rendered arm's and a real camera's
        (:class:`legvs.real.servo.Servo`) alike.

        Args:
            rgb: ``(H, W, 3)`` RGB or ``(H, W)`` grey frame, at the camera's resolution or an
                integer multiple of it (a supersampled render, area-averaged first).
            intrinsics: The camera's (ideal pinhole) intrinsics.
            order: Highest moment order.
            config: Segmentation settings, and the noise a simulation adds.
            rng: The noise's generator (simulations).
            lens: A calibrated camera's lens: image points are undistorted through it, a
                dense frame is remapped to its ideal pinhole first; None (or no distortion)
                for an ideal pinhole.

        Raises:
            TargetLost: when the target is not found whole inside the frame.
        """


def plane_view(intrinsics: Intrinsics, T_oc: pin.SE3) -> np.ndarray | None:
    """``(5, 2)`` points of the target's plane ``z = 0`` [m] that the image's four corners
    and its centre see from ``T_oc`` (camera in the target frame); None when a ray misses
    it (the view reaches the horizon)."""
    w, h = intrinsics.width, intrinsics.height
    uv = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5],
                   [intrinsics.u0, intrinsics.v0]])  # fmt: skip
    rays = np.c_[intrinsics.to_normalized(uv), np.ones(5)] @ T_oc.rotation.T
    o = T_oc.translation
    if np.any(rays[:, 2] <= 1e-9) or o[2] >= 0:
        return None
    return o[:2] + rays[:, :2] * (-o[2] / rays[:, 2])[:, None]


def closest_pair(points: npt.ArrayLike) -> tuple[int, int, float]:
    """Indices and distance of the two closest rows of ``points`` (``(N, 2)``; ``(0, 1,
    inf)`` for fewer than two)."""
    p = np.asarray(points, dtype=float)
    best = (0, 1, float("inf"))
    for i in range(len(p) - 1):  # O(N^2) in rows of numpy: fine for the schema's 10^4
        d = np.linalg.norm(p[i + 1 :] - p[i], axis=1)
        j = int(np.argmin(d))
        if d[j] < best[2]:
            best = (i, i + 1 + j, float(d[j]))
    return best


def symmetry_order(points: npt.ArrayLike, max_order: int = 8, tol: float = 1e-9) -> int:
    """Largest ``k <= max_order`` such that turning the planar target by ``2 pi / k`` about
    its centroid maps it onto itself (1: no rotational symmetry).

    Args:
        points: ``(N, 2)`` target points or polygon vertices [m].
        tol: Match tolerance relative to the target's size.
    """
    p = np.asarray(points, dtype=float)
    c = p.mean(axis=0)
    q = p - c
    size = max(float(np.abs(q).max()), 1e-300)
    for k in range(max_order, 1, -1):
        a = 2.0 * math.pi / k
        R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        turned = q @ R.T
        d = np.linalg.norm(turned[:, None, :] - q[None, :, :], axis=-1)
        if np.all(d.min(axis=1) < tol * size) and np.all(d.min(axis=0) < tol * size):
            return k
    return 1
