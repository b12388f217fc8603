"""A free-flying camera looking at a planar target (no rendering, exact geometry).

The camera pose ``T_wc`` is integrated exactly over each period with Pinocchio's ``exp6``
(the twist is held constant during the period). The target lies on the plane ``z = 0`` of
the world frame ``w``; its points (or polygon vertices) are projected, the plane
parameters ``(A, B, C)`` come from the pose, and Gaussian image noise can be added in
pixels through the intrinsics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.camera import Intrinsics
from legvs.errors import InputError, expect
from legvs.geometry import integrate, plane_parameters, project, transform_points
from legvs.moments.geometric import KINDS, Moments, shape_moments


@dataclass(frozen=True)
class Target:
    """A planar target on the world plane ``z = 0``.

    Attributes:
        points: ``(N, 2)`` points (``kind="points"``) or polygon vertices (``"region"``) [m].
        kind: ``points`` (discrete moments) or ``region`` (moments of the polygon's interior).
    """

    points: np.ndarray
    kind: str = "points"

    def __post_init__(self) -> None:
        expect(self.kind in KINDS, "target.kind", f"one of {KINDS}", self.kind)
        pts = np.asarray(self.points, dtype=float)
        n_min = 3 if self.kind == "region" else 1
        expect(
            pts.ndim == 2 and pts.shape[1] == 2 and len(pts) >= n_min,
            "target.points",
            f"an (N, 2) array with N >= {n_min}",
            pts.shape,
        )
        object.__setattr__(self, "points", pts)

    @property
    def points_3d(self) -> np.ndarray:
        """``(N, 3)`` points in the world frame."""
        return np.c_[self.points, np.zeros(len(self.points))]

    def moments(self, xy: npt.ArrayLike, order: int) -> Moments:
        """Moments of the projected target (discrete or polygon)."""
        return shape_moments(xy, self.kind, order)

    def centroid(self) -> np.ndarray:
        """Centre of gravity on the plane (mean of points, or polygon area centroid) [m]."""
        m = self.moments(self.points, 1).m
        return np.array([m[1, 0], m[0, 1]]) / m[0, 0]


def desired_pose(target: Target, depth: float = 0.5) -> pin.SE3:
    """Camera parallel to the target plane at ``depth`` [m], optical axis through the centroid."""
    expect(depth > 0, "desired depth", "a positive distance in metres", depth)
    c = target.centroid()
    return pin.SE3(np.eye(3), np.array([c[0], c[1], -depth]))


def offset_pose(
    target: Target,
    T_wc_star: pin.SE3,
    translation: npt.ArrayLike = (0.0, 0.0, 0.0),
    rotation_rpy_deg: npt.ArrayLike = (0.0, 0.0, 0.0),
) -> pin.SE3:
    """A start pose displaced from the desired one, keeping the target in view.

    The desired camera is first rotated about the target centroid by
    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` expressed in the desired camera's axes (an orbit that
    keeps the centroid on the optical axis), then translated by ``translation`` along its
    own axes [m].
    """
    c = target.centroid()
    T_wp = pin.SE3(T_wc_star.rotation, np.array([c[0], c[1], 0.0]))  # pivot, camera axes
    R = pin.rpy.rpyToMatrix(*np.radians(np.asarray(rotation_rpy_deg, dtype=float)))
    T = T_wp * pin.SE3(R, np.zeros(3)) * T_wp.inverse() * T_wc_star
    return T * pin.SE3(np.eye(3), np.asarray(translation, dtype=float))


@dataclass(frozen=True)
class Observation:
    """What the camera sees at one instant.

    Attributes:
        xy: ``(N, 2)`` normalized image coordinates of the points / vertices.
        plane: ``(A, B, C)`` of the target plane [1/m].
        moments: Moment table of the observed target.
    """

    xy: np.ndarray
    plane: np.ndarray
    moments: Moments


class TargetLost(InputError):
    """The target left the field of view (or went behind the camera)."""


class FreeFlyingCamera:
    """A camera moving with commanded body twists in front of a :class:`Target`.

    Args:
        target: The planar target.
        T_wc: Initial camera pose in the world.
        intrinsics: Camera intrinsics (field of view and pixel noise scale).
        noise_px: Standard deviation of Gaussian image noise [pixel], 0 for none.
        seed: Seed of the noise generator.
        order: Order of the moment tables produced by :meth:`observe`.
    """

    def __init__(
        self,
        target: Target,
        T_wc: pin.SE3,
        intrinsics: Intrinsics,
        order: int,
        noise_px: float = 0.0,
        seed: int = 0,
    ) -> None:
        expect(noise_px >= 0, "noise.pixel_sigma", "a standard deviation >= 0 px", noise_px)
        self.target = target
        self.T_wc = T_wc
        self.intrinsics = intrinsics
        self.order = order
        self.noise_px = noise_px
        self._rng = np.random.default_rng(seed)

    def observe(self, noisy: bool = True) -> Observation:
        """Project the target; raise :class:`TargetLost` if it is not fully in view."""
        T_cw = self.T_wc.inverse()
        p_c = transform_points(T_cw, self.target.points_3d)
        if np.any(p_c[:, 2] <= 1e-6):
            raise TargetLost("target behind the camera")
        xy = project(p_c)
        if not self.intrinsics.in_view(xy):
            raise TargetLost("target left the field of view")
        if noisy and self.noise_px > 0:
            sigma = self.noise_px / np.array([self.intrinsics.px, self.intrinsics.py])
            xy = xy + self._rng.normal(size=xy.shape) * sigma
        return Observation(xy, plane_parameters(T_cw), self.target.moments(xy, self.order))

    def step(self, v_c: npt.ArrayLike, dt: float) -> None:
        """Apply the body twist ``v_c`` [m/s, rad/s] during ``dt`` [s] (exact integration)."""
        self.T_wc = integrate(self.T_wc, v_c, dt)
