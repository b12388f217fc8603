"""A free-flying camera looking at a planar target (no rendering, exact geometry).

The camera pose ``T_wc`` is integrated exactly over each period with Pinocchio's ``exp6``
(the twist is held constant during the period). The target lies on the plane ``z = 0`` of
the world frame ``w``; its points (or polygon vertices) are projected, the plane
parameters ``(A, B, C)`` come from the pose, and Gaussian image noise can be added in
pixels through the intrinsics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics, pixels_inside
from legvs.core.geometry import integrate, inverse_pose, perspective, plane_of, rigid_transform
from legvs.core.kernel import kernel
from legvs.errors import TargetLost, expect
from legvs.sim.base import Backend, BackendPlan
from legvs.sim.models import World
from legvs.sim.observation import Observation
from legvs.targets import Target
from legvs.targets.poses import equivalent_goals


@kernel(loop=True)
def view(
    H_cw: np.ndarray, p_w: np.ndarray, intr: np.ndarray, box: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float, float, bool]:
    """Image of world points seen from ``H_cw``: ``(xy, plane, d, z_min, in_view)``.

    One compiled call chaining :func:`~legvs.core.geometry.rigid_transform`,
    :func:`~legvs.core.geometry.perspective`, :func:`~legvs.camera.intrinsics.pixels_inside` and
    :func:`~legvs.core.geometry.plane_of` (``d``: distance from the camera to the plane).
    """
    xy, z_min = perspective(rigid_transform(H_cw, p_w))
    plane, d = plane_of(H_cw)
    return xy, plane, d, z_min, pixels_inside(xy, intr, box)


class FreeFlyingCamera(Backend):
    """A camera moving with commanded body twists in front of a :class:`Target`.

    The world frame is the target's frame.

    Args:
        target: The planar target.
        T_wc: Initial camera pose in the world.
        intrinsics: Camera intrinsics (field of view and pixel noise scale).
        noise_px: Standard deviation of Gaussian image noise [pixel], 0 for none.
        seed: Seed of the noise generator.
        order: Order of the moment tables produced by :meth:`observe`.
        frame_sigma: Grey-level noise of the frames of a dense target [grey levels], applied
            to its moments as the measurement of a noisy frame would see it
            (:mod:`legvs.sim.frame_noise`), 0 for none. A scene (a target that fills the
            view) is rendered instead, and its frames measured with this noise added.
        lighting: ``(gain, offset)`` of a scene's frames after the goal [grey levels].
    """

    def __init__(
        self,
        target: Target,
        T_wc: pin.SE3,
        intrinsics: Intrinsics,
        order: int,
        noise_px: float = 0.0,
        seed: int = 0,
        frame_sigma: float = 0.0,
        lighting: tuple[float, float] = (1.0, 0.0),
    ) -> None:
        expect(noise_px >= 0, "noise.pixel_sigma", "a standard deviation >= 0 px", noise_px)
        expect(
            frame_sigma == 0 or target.dense,
            "noise.frame_sigma",
            "0 for a point target (frame noise is modelled for dense targets)",
            frame_sigma,
        )
        self.target = target
        self._T_wc = T_wc
        self.intrinsics = intrinsics
        self.order = order
        self.noise_px = noise_px
        self._rng = np.random.default_rng(seed)
        self._box = intrinsics.view_box()
        self._sigma = noise_px / np.array([intrinsics.px, intrinsics.py])
        self._frame = None
        self._vision = None
        if target.fills_view:  # rendered and measured, like a frame of the arm's camera
            from legvs.vision.config import VisionConfig

            self._vision = VisionConfig(frame_noise=frame_sigma, lighting=tuple(lighting))
        elif frame_sigma > 0:
            from legvs.sim.frame_noise import FrameNoise

            self._frame = FrameNoise(frame_sigma)
            ink = target.ink_outline  # type: ignore[attr-defined]
            self._ink_3d = np.c_[ink, np.zeros(len(ink))]

    @property
    def T_wc(self) -> pin.SE3:
        """Camera pose in the target (world) frame."""
        return self._T_wc

    def goal_poses(self, T_wc_star: pin.SE3) -> np.ndarray:
        return equivalent_goals(T_wc_star, self.target.points, k=self.target.symmetry_order())

    def reset(self, placement: pin.SE3) -> None:
        """Put the camera at the pose ``placement`` (target frame)."""
        self._T_wc = placement

    def observe(self, noisy: bool = True) -> Observation:
        """Project the target; raise :class:`TargetLost` if it is not fully in view."""
        H_cw = inverse_pose(self.T_wc.homogeneous)
        xy, plane, d, z_min, inside = view(H_cw, self.target.points_3d, *self._box)
        if self._vision is not None:  # a scene: the view is rendered and measured
            from legvs.moments.planar import plane_homography
            from legvs.vision.config import VisionConfig

            if plane[2] <= 0:
                raise TargetLost("camera behind the poster's plane")
            vision = self._vision if noisy else VisionConfig()
            frame = self.target.render(plane_homography(pin.SE3(H_cw)))  # type: ignore[attr-defined]
            det = self.target.measure(frame, self.intrinsics, self.order, vision, self._rng)
            return Observation(xy, plane, det.moments)
        if z_min <= 1e-6:
            raise TargetLost("target behind the camera")
        if abs(d) < 1e-12:
            raise TargetLost("camera centre on the target plane (target seen edge-on)")
        if not inside:
            raise TargetLost("target left the field of view")
        if noisy and self.noise_px > 0:
            xy = xy + self._rng.normal(size=xy.shape) * self._sigma
        m = self.target.moments(xy, self.order)
        if noisy and self._frame is not None:
            from legvs.sim.frame_noise import measurement_window, noisy_moments

            ink, _ = perspective(rigid_transform(H_cw, self._ink_3d))
            window = measurement_window(ink, self.intrinsics, self._frame.growth_px)
            m = noisy_moments(m, window, self.intrinsics, self._frame, self._rng)
        return Observation(xy, plane, m)

    def step(self, v_c: npt.ArrayLike, dt: float) -> None:
        """Apply the body twist ``v_c`` [m/s, rad/s] during ``dt`` [s] (exact integration)."""
        self._T_wc = integrate(self._T_wc, v_c, dt)


@dataclass(frozen=True)
class KinematicPlan(BackendPlan):
    """A free-flying camera: goal and start are camera poses in the target frame."""

    @classmethod
    def resolve(
        cls, world: World, T_oc_star: pin.SE3, start: pin.SE3, settings: Any = None
    ) -> KinematicPlan:
        """Plan a free-flying run (nothing to resolve: the poses are the placements).

        Args:
            world: Camera, target and noise.
            T_oc_star: Desired camera pose in the target frame.
            start: Start camera pose in the target frame.
            settings: None (the free-flying camera has no settings of its own).
        """
        if not isinstance(start, pin.SE3):
            raise TypeError("the free-flying camera starts from a pose")  # checked by the schema
        return cls(T_oc_star, start, world, settings)

    def build(self, order: int) -> FreeFlyingCamera:
        n = self.world.noise
        return FreeFlyingCamera(
            self.world.target.target,
            self.start,
            self.world.camera.intrinsics,
            order,
            n.pixel_sigma,
            n.seed,
            n.frame_sigma,
            n.lighting,
        )
