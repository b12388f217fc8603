"""Camera poses relative to a target: the desired pose, offsets from it, and the goal poses
that see the same image (a target with a rotational symmetry)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import expect
from legvs.targets.base import Target, symmetry_order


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


def equivalent_goals(
    T_wc_star: pin.SE3, points: npt.ArrayLike, T_wo: pin.SE3 | None = None, k: int | None = None
) -> np.ndarray:
    """Goal poses that see the same image as ``T_wc_star``: ``(k, 4, 4)``, the first one
    ``T_wc_star`` itself.

    With ``k = symmetry_order(points)`` and ``S_j`` the rotation by ``2 pi j / k`` about the
    target's normal through its centroid (of the points, which is the symmetry centre),
    expressed in the world, ``S_j T_wc_star`` sees ``S_j^-1 P = P``.

    Args:
        T_wc_star: The desired camera pose in the world.
        points: ``(N, 2)`` target points on the plane ``z_o = 0`` of the target frame [m].
        T_wo: Target frame in the world (default: the world frame).
        k: The target's symmetry order (default: that of ``points``;
            :meth:`legvs.targets.base.Target.symmetry_order`).
    """
    p = np.asarray(points, dtype=float)
    k = symmetry_order(p) if k is None else k
    c = np.r_[p.mean(axis=0), 0.0]
    T_wo = pin.SE3.Identity() if T_wo is None else T_wo
    goals = []
    for j in range(k):
        a = 2.0 * math.pi * j / k
        turn = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, a), c - pin.rpy.rpyToMatrix(0.0, 0.0, a) @ c)
        goals.append((T_wo * turn * T_wo.inverse() * T_wc_star).homogeneous)
    return np.ascontiguousarray(goals)
