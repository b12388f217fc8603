"""Planar shapes seen from a camera: the plane-to-image homography and its derivative.

A planar target lies on the plane ``z_o = 0`` of its object frame ``o``; the camera frame
``c`` (vision convention) sees it through ``T_co``. A plane point ``(X, Y)`` has camera
coordinates ``P = X r1 + Y r2 + t`` (``r1, r2`` the first two columns of ``R_co``, ``t`` its
translation), i.e. ``P = H (X, Y, 1)`` with the homography ``H = [r1 r2 t]``, and normalized
image coordinates ``(x, y) = (P_x / P_z, P_y / P_z)``. A homography maps straight segments
to straight segments, so the image of a polygon is the polygon of the images of its
vertices, and moments computed by Green's theorem on projected edges are exact.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import TargetLost


def plane_homography(T_co: pin.SE3) -> np.ndarray:
    """``H = [r1 r2 t]`` (3x3): camera coordinates ``P = H (X, Y, 1)`` of plane points."""
    R, t = T_co.rotation, T_co.translation
    return np.c_[R[:, 0], R[:, 1], t]


def project_plane(T_co: pin.SE3, XY: npt.ArrayLike, dXY: npt.ArrayLike | None = None):
    """Normalized image of plane points ``(N, 2)`` [m], and of tangents if given.

    With ``P = H (X, Y, 1)`` and ``dP = H (dX, dY, 0)``: ``x = P_x / P_z`` and
    ``dx = (dP_x P_z - P_x dP_z) / P_z^2`` (likewise ``y``).

    Args:
        T_co: Pose of the object frame in the camera frame.
        XY: ``(N, 2)`` plane points [m].
        dXY: Optional ``(N, 2)`` tangent vectors at those points (any unit).

    Returns:
        ``xy`` ``(N, 2)``, or ``(xy, dxy)`` when ``dXY`` is given.

    Raises:
        TargetLost: when a point is not in front of the camera (``P_z <= 1e-9``).
    """
    H = plane_homography(T_co)
    XY = np.asarray(XY, dtype=float)
    P = XY @ H[:, :2].T + H[:, 2]
    z = P[:, 2]
    if not np.min(z) > 1e-9:
        raise TargetLost(f"target point behind the camera (min Z = {np.min(z):.3g} m)")
    xy = P[:, :2] / z[:, None]
    if dXY is None:
        return xy
    dP = np.asarray(dXY, dtype=float) @ H[:, :2].T
    dxy = (dP[:, :2] - xy * dP[:, 2:3]) / z[:, None]
    return xy, dxy


def fit_homography(XY: npt.ArrayLike, xy: npt.ArrayLike) -> np.ndarray:
    """The plane-to-image homography ``H`` (3x3) with ``xy ~ H (X, Y, 1)``, from N >= 4 points.

    Direct linear transform (least squares over all points, exact for exact images), with
    the scale of a rigid pose: ``|H e1| = 1``, so that ``H = [r1 r2 t]`` when the images come
    from a camera pose (:func:`plane_homography`) and ``P_z`` is the depth [m].

    Args:
        XY: ``(N, 2)`` plane points [m], not all on one line.
        xy: ``(N, 2)`` their normalized images.
    """
    XY = np.asarray(XY, dtype=float)
    xy = np.asarray(xy, dtype=float)
    n = len(XY)
    A = np.zeros((2 * n, 9))
    X1 = np.c_[XY, np.ones(n)]
    A[0::2, 0:3] = X1
    A[0::2, 6:9] = -xy[:, :1] * X1
    A[1::2, 3:6] = X1
    A[1::2, 6:9] = -xy[:, 1:] * X1
    H = np.linalg.svd(A)[2][-1].reshape(3, 3)
    H = H / np.linalg.norm(H[:, 0])
    if np.mean(X1 @ H[2]) < 0:  # points in front of the camera: P_z > 0
        H = -H
    return H


def project_homography(H: np.ndarray, XY: npt.ArrayLike) -> np.ndarray:
    """Normalized images ``(N, 2)`` of plane points through ``H`` (:func:`fit_homography`).

    Raises:
        TargetLost: when a point is not in front of the camera.
    """
    XY = np.asarray(XY, dtype=float)
    P = XY @ H[:, :2].T + H[:, 2]
    if not np.min(P[:, 2]) > 1e-9:
        raise TargetLost(f"target point behind the camera (min Z = {np.min(P[:, 2]):.3g} m)")
    return P[:, :2] / P[:, 2:]
