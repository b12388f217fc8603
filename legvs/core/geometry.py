"""Rigid transforms, planes and projection.

Poses are :class:`pinocchio.SE3` objects. ``T_ab`` maps coordinates in frame ``b`` to frame
``a`` (``p_a = T_ab * p_b``). The camera frame ``c`` follows the vision convention of
:mod:`legvs.camera.intrinsics`; the target (object) frame ``o`` has the target on its
plane ``z = 0``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.core.kernel import inline_kernel, kernel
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
    Computed by the compiled :func:`exp6` and :func:`compose` (the batched free-flying loop
    calls the same kernels, so both loops follow the same poses to the last bit).
    """
    nu = np.ascontiguousarray(v_c, dtype=float).reshape(6) * dt
    return pin.SE3(compose(T_wc.homogeneous, exp6(nu)))


@inline_kernel
def identity4(out: np.ndarray | None = None) -> np.ndarray:
    """The ``(4, 4)`` identity, written into ``out`` when given (else a new array)."""
    if out is None:
        return np.eye(4)
    for i in range(4):
        for j in range(4):
            out[i, j] = 1.0 if i == j else 0.0
    return out


@kernel
def exp6(nu: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``exp([nu])`` of a twist ``nu = (v, w) dt`` [m, rad] as a ``(4, 4)`` matrix.

    ``R = I + a [w]x + b [w]x^2``, ``t = (I + b [w]x + c [w]x^2) v`` with
    ``a = sin(t)/t``, ``b = (1 - cos t)/t^2``, ``c = (t - sin t)/t^3``, ``t = |w|``
    (Taylor series below ``t = 1e-4`` for ``a, b`` and ``t = 1e-2`` for ``c``, where the
    closed forms lose digits). ``out``: an optional ``(4, 4)`` array to write into.
    """
    w0, w1, w2 = nu[3], nu[4], nu[5]
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    t = math.sqrt(t2)
    if t2 < 1e-8:
        a = 1.0 - t2 / 6.0
        b = 0.5 - t2 / 24.0
    else:
        h = math.sin(0.5 * t) / t
        a = math.sin(t) / t
        b = 2.0 * h * h  # (1 - cos t) / t^2 without cancellation
    if t2 < 1e-4:
        c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        c = (t - math.sin(t)) / (t2 * t)
    WW = np.zeros((2, 3, 3))  # [w]x and [w]x^2, one allocation (a nested list literal is 9)
    W, W2 = WW[0], WW[1]
    W[0, 1], W[0, 2], W[1, 0], W[1, 2], W[2, 0], W[2, 1] = -w2, w1, w2, -w0, -w1, w0
    for i in range(3):
        for j in range(3):
            for m in range(3):
                W2[i, j] += W[i, m] * W[m, j]
    H = identity4(out)
    for i in range(3):
        for j in range(3):
            H[i, j] += a * W[i, j] + b * W2[i, j]
        for j in range(3):
            V = (1.0 if i == j else 0.0) + b * W[i, j] + c * W2[i, j]
            H[i, 3] += V * nu[j]
    return H


@kernel
def inverse_pose(H: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``[[R^T, -R^T t], [0, 1]]`` of ``H = [[R, t], [0, 1]]`` (into ``out``, not ``H``,
    when given)."""
    out = identity4(out)
    for i in range(3):
        for j in range(3):
            out[i, j] = H[j, i]
        out[i, 3] = -(H[0, i] * H[0, 3] + H[1, i] * H[1, 3] + H[2, i] * H[2, 3])
    return out


@kernel
def compose(A: np.ndarray, B: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``A B`` of two ``(4, 4)`` rigid transforms: ``[[R_A R_B, R_A t_B + t_A], [0, 1]]``
    (into ``out``, neither ``A`` nor ``B``, when given)."""
    out = identity4(out)
    for i in range(3):
        for j in range(4):
            s = 0.0
            for m in range(3):
                s += A[i, m] * B[m, j]
            out[i, j] = s + (A[i, 3] if j == 3 else 0.0)
    return out


@kernel(loop=True)
def rigid_transform(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``R p + t`` row by row, with ``H = [[R, t], [0, 1]]``."""
    out = np.empty((p.shape[0], 3))
    for k in range(p.shape[0]):
        for i in range(3):
            out[k, i] = H[i, 0] * p[k, 0] + H[i, 1] * p[k, 1] + H[i, 2] * p[k, 2] + H[i, 3]
    return out


def transform_points(T_ab: pin.SE3, p_b: npt.ArrayLike) -> np.ndarray:
    """Apply ``T_ab`` to points ``(N, 3)`` given in frame ``b``."""
    return rigid_transform(T_ab.homogeneous, np.ascontiguousarray(p_b, dtype=float).reshape(-1, 3))


@kernel(loop=True)
def perspective(p: np.ndarray) -> tuple[np.ndarray, float]:
    """``(X/Z, Y/Z)`` of each row and the smallest ``Z``."""
    xy = np.empty((p.shape[0], 2))
    z_min = np.inf
    for k in range(p.shape[0]):
        z_min = min(z_min, p[k, 2])
        xy[k, 0] = p[k, 0] / p[k, 2]
        xy[k, 1] = p[k, 1] / p[k, 2]
    return xy, z_min


def project(p_c: npt.ArrayLike) -> np.ndarray:
    """Perspective projection ``(X/Z, Y/Z)`` of camera-frame points ``(N, 3)``.

    Raises:
        InputError: if a point is not strictly in front of the camera.
    """
    xy, z_min = perspective(np.ascontiguousarray(p_c, dtype=float).reshape(-1, 3))
    if not z_min > 1e-9:
        raise InputError(
            f"project: expected points in front of the camera (Z > 0), got min Z = {z_min:.3g} m"
        )
    return xy


def plane_parameters(T_co: pin.SE3) -> np.ndarray:
    """Plane ``z_o = 0`` of the object frame seen from the camera: ``1/Z = A x + B y + C``.

    With ``n`` the plane normal and ``d = n . t_co`` its distance, both in the camera
    frame, a plane point satisfies ``n . (x, y, 1) Z = d``; hence ``(A, B, C) = n / d``.

    Returns:
        ``(3,)`` array ``(A, B, C)`` [1/m].
    """
    abc, d = plane_of(T_co.homogeneous)
    if abs(d) < 1e-12:
        raise InputError("plane_parameters: the camera centre lies on the target plane")
    return abc


@kernel
def plane_of(H: np.ndarray) -> tuple[np.ndarray, float]:
    """``(n / d, d)`` with ``n = R[:, 2]``, ``d = n . t`` of ``H = [[R, t], [0, 1]]``."""
    d = H[0, 2] * H[0, 3] + H[1, 2] * H[1, 3] + H[2, 2] * H[2, 3]
    abc = np.empty(3)
    for i in range(3):
        abc[i] = H[i, 2] / d
    return abc, d


def pose_errors(T_wc: npt.ArrayLike, T_wc_star: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """Translation [m] and rotation [deg] errors of poses to the desired one.

    The rotation error is the angle of ``R*^T R``: ``acos((tr(R*^T R) - 1) / 2)``.

    Args:
        T_wc: ``(n, 4, 4)`` homogeneous poses (or one ``(4, 4)``).
        T_wc_star: The desired pose.

    Returns:
        ``(n,)`` translation and ``(n,)`` rotation errors (scalars' arrays for one pose).
    """
    H = np.asarray(T_wc, dtype=float)
    H_star = T_wc_star.homogeneous
    dt = np.linalg.norm(H[..., :3, 3] - H_star[:3, 3], axis=-1)
    cos = (np.einsum("ij,...ij->...", H_star[:3, :3], H[..., :3, :3]) - 1.0) / 2.0
    return dt, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def pose_error(T_wc: pin.SE3, T_wc_star: pin.SE3) -> tuple[float, float]:
    """Translation [m] and rotation [deg] error between a pose and the desired one."""
    dt, dr = pose_errors(T_wc.homogeneous, T_wc_star)
    return float(dt), float(dr)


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
