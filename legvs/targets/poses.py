"""Camera poses relative to a target: the desired pose and offsets from it."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import expect
from legvs.targets.base import Target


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
