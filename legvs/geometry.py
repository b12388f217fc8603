"""Rigid transforms, planes and projection.

Poses are :class:`pinocchio.SE3` objects. ``T_ab`` maps coordinates in frame ``b`` to frame
``a`` (``p_a = T_ab * p_b``). The camera frame ``c`` follows the vision convention of
:mod:`legvs.camera`; the target (object) frame ``o`` has the target on its plane ``z = 0``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import InputError


def se3(rotation: npt.ArrayLike | None = None, translation: npt.ArrayLike | None = None) -> pin.SE3:
    """Build an SE(3) element from a 3x3 rotation and a translation [m]."""
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    t = np.zeros(3) if translation is None else np.asarray(translation, dtype=float)
    return pin.SE3(R, t)


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` [rad] (Pinocchio's convention)."""
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def rotvec(omega: npt.ArrayLike) -> np.ndarray:
    """Rotation matrix ``exp([omega]x)`` of a rotation vector [rad]."""
    return pin.exp3(np.asarray(omega, dtype=float))


def integrate(T_wc: pin.SE3, v_c: npt.ArrayLike, dt: float) -> pin.SE3:
    """Move a frame by a constant body twist ``v_c`` [m/s, rad/s] during ``dt`` [s].

    ``T_wc(t + dt) = T_wc(t) exp6(v_c dt)``: exact for a twist held constant over the period.
    """
    v = np.asarray(v_c, dtype=float) * dt
    return T_wc * pin.exp6(pin.Motion(v[:3], v[3:]))


def transform_points(T_ab: pin.SE3, p_b: npt.ArrayLike) -> np.ndarray:
    """Apply ``T_ab`` to points ``(N, 3)`` given in frame ``b``."""
    p = np.asarray(p_b, dtype=float)
    return p @ T_ab.rotation.T + T_ab.translation


def project(p_c: npt.ArrayLike) -> np.ndarray:
    """Perspective projection ``(X/Z, Y/Z)`` of camera-frame points ``(N, 3)``.

    Raises:
        InputError: if a point is not strictly in front of the camera.
    """
    p = np.asarray(p_c, dtype=float)
    if np.any(p[:, 2] <= 1e-9):
        raise InputError(
            "project: expected points in front of the camera (Z > 0), "
            f"got min Z = {p[:, 2].min():.3g} m"
        )
    return p[:, :2] / p[:, 2:3]


def plane_parameters(T_co: pin.SE3) -> np.ndarray:
    """Plane ``z_o = 0`` of the object frame seen from the camera: ``1/Z = A x + B y + C``.

    With ``n`` the plane normal and ``d = n . t_co`` its distance, both in the camera
    frame, a plane point satisfies ``n . (x, y, 1) Z = d``; hence ``(A, B, C) = n / d``.

    Returns:
        ``(3,)`` array ``(A, B, C)`` [1/m].
    """
    n = T_co.rotation[:, 2]
    d = float(n @ T_co.translation)
    if abs(d) < 1e-12:
        raise InputError("plane_parameters: the camera centre lies on the target plane")
    return n / d


def pose_error(T_wc: pin.SE3, T_wc_star: pin.SE3) -> tuple[float, float]:
    """Translation [m] and rotation [deg] error between a pose and the desired one."""
    T_err = T_wc_star.inverse() * T_wc
    dt = float(np.linalg.norm(T_wc.translation - T_wc_star.translation))
    cos = (np.trace(T_err.rotation) - 1.0) / 2.0
    return dt, math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def triangulate_polygon(xy: npt.ArrayLike) -> np.ndarray:
    """Ear-clipping triangulation of a simple polygon (convex or not, either orientation).

    Args:
        xy: ``(N, 2)`` vertices in order, N >= 3, no self-intersection.

    Returns:
        ``(N - 2, 3)`` vertex indices of counter-clockwise triangles.

    Raises:
        InputError: if no ear can be found (self-intersecting or degenerate polygon).
    """
    p = np.asarray(xy, dtype=float)
    idx = list(range(len(p)))
    x, y = p[:, 0], p[:, 1]
    if float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) < 0:
        idx.reverse()  # counter-clockwise from here on

    def cross(a: int, b: int, c: int) -> float:
        return float(
            (p[b, 0] - p[a, 0]) * (p[c, 1] - p[a, 1]) - (p[b, 1] - p[a, 1]) * (p[c, 0] - p[a, 0])
        )

    triangles: list[tuple[int, int, int]] = []
    while len(idx) > 3:
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if cross(a, b, c) <= 1e-15:
                continue  # reflex or flat corner: not an ear
            inside = any(
                cross(a, b, j) >= 0 and cross(b, c, j) >= 0 and cross(c, a, j) >= 0
                for j in idx
                if j not in (a, b, c)
            )
            if not inside:
                triangles.append((a, b, c))
                del idx[k]
                break
        else:
            raise InputError(
                "polygon: expected a simple (non self-intersecting) polygon, got one with no ear"
            )
    triangles.append((idx[0], idx[1], idx[2]))
    return np.array(triangles, dtype=int)
