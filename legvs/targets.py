"""Planar targets: the paper's point sets and the :class:`Target` type.

A target lies on the plane ``z = 0`` of its object frame ``o`` (points in metres); the
camera looks at it from ``z < 0``. :func:`desired_pose` and :func:`offset_pose` give camera
poses in that frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import expect
from legvs.moments.geometric import KINDS, Moments, shape_moments

#: Symmetric target of the paper's simulations: a square of side 0.2 m.
SQUARE = np.array([[-0.1, 0.1], [0.1, 0.1], [0.1, -0.1], [-0.1, -0.1]])

#: Non-symmetric quadrilateral (the text's second point is garbled; this reading is used).
QUADRILATERAL = np.array([[-0.1, 0.1], [0.1, 0.0], [0.35, -0.45], [-0.01, -0.25]])

TARGETS: dict[str, np.ndarray] = {"square": SQUARE, "quadrilateral": QUADRILATERAL}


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

    @functools.cached_property
    def points_3d(self) -> np.ndarray:
        """``(N, 3)`` points in the world frame (read-only, computed once)."""
        p = np.c_[self.points, np.zeros(len(self.points))]
        p.flags.writeable = False
        return p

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
