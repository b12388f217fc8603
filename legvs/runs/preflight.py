"""Checks a run would fail on, done before it moves (so ``legvs validate`` catches them).

:func:`check_target` refuses targets that no feature can use: repeated dots, dots that
overlap once drawn, polygons whose edges cross. :func:`check_goal` evaluates the feature
set at the desired pose with the exact moments of the target (what the free-flying
backend measures; a rendering backend measures them to within the pixel grid), so a set
undefined at the goal (two dots, collinear dots, an isotropic square for ``alpha``) is
refused with the key to change instead of failing once the run starts.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.core.geometry import plane_parameters, project, transform_points
from legvs.errors import InputError, LegvsError
from legvs.features.base import FeatureSet
from legvs.targets import Target


def _closest_pair(p: np.ndarray) -> tuple[int, int, float]:
    """Indices and distance of the two closest rows of ``p`` (``(N, 2)``, N >= 2)."""
    best = (0, 1, float("inf"))
    for i in range(len(p) - 1):  # O(N^2) in rows of numpy: fine for the schema's 10^4
        d = np.linalg.norm(p[i + 1 :] - p[i], axis=1)
        j = int(np.argmin(d))
        if d[j] < best[2]:
            best = (i, i + 1 + j, float(d[j]))
    return best


def _crossing_edges(v: np.ndarray) -> tuple[int, int] | None:
    """Two non-adjacent edges of the closed polygon ``v`` that intersect, or None."""
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)  # edge k: a[k] -> b[k]

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))  # fmt: skip

    for i in range(n):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]  # edge n-1 shares vertex 0 with edge 0
        if not len(j):
            continue
        o1 = orient(a[i], b[i], a[j])
        o2 = orient(a[i], b[i], b[j])
        o3 = orient(a[j], b[j], a[i])
        o4 = orient(a[j], b[j], b[i])
        collinear = (o1 == 0) & (o2 == 0)  # then they meet only if their ranges overlap
        lo_i, hi_i = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
        lo_j, hi_j = np.minimum(a[j], b[j]), np.maximum(a[j], b[j])
        overlap = np.all((lo_j <= hi_i) & (lo_i <= hi_j), axis=1)
        hit = np.where(collinear, overlap, (o1 * o2 <= 0) & (o3 * o4 <= 0))
        if np.any(hit):
            return i, int(j[np.argmax(hit)])
    return None


def check_target(target: Target, renders: bool) -> None:
    """Refuse a target no run can use.

    Args:
        target: The target (object frame).
        renders: Whether the backend draws it (then dots must not overlap).

    Raises:
        InputError: ``target.points: ...`` (repeated points, crossing polygon edges) or
            ``target.dot_radius: ...`` (dots overlapping once drawn).
    """
    p = np.asarray(target.points, dtype=float)
    if len(p) < 2:
        return
    i, j, d = _closest_pair(p)
    if d < 1e-9:
        raise InputError(
            f"target.points: expected distinct points, got point {j} equal to point {i} "
            f"({p[i].tolist()})"
        )
    radius = getattr(target, "dot_radius", None)
    if renders and radius is not None and 2 * radius >= d:
        raise InputError(
            f"target.dot_radius: expected dots that do not overlap (a radius below half the "
            f"closest distance, {d / 2:.4g} m, between points {i} and {j}), got {radius:g}"
        )
    if target.dense and len(p) >= 4:
        edges = _crossing_edges(p)
        if edges is not None:
            raise InputError(
                f"target.points: expected a simple polygon (edges that do not cross), got "
                f"edges {edges[0]} and {edges[1]} crossing"
            )


def check_goal(features: FeatureSet, target: Target, T_oc_star: pin.SE3) -> None:
    """Evaluate ``features`` at the desired pose with the target's exact moments.

    Raises:
        InputError: ``features.set: expected features defined at the desired pose, got ...``
            or ``target.points: ...`` when the target's moments are degenerate there.
    """
    if features.scene_only and not target.fills_view:
        raise InputError(
            f"features.set: expected a set for target kind {target.kind!r} (the set "
            f"{features.name!r} reads a scene's frame: target.kind scene), got {features.name!r}"
        )
    T_co = T_oc_star.inverse()
    xy = project(transform_points(T_co, target.points_3d))
    plane = plane_parameters(T_co)
    order = features.moment_order()
    try:
        m = target.moments(xy, order)
    except LegvsError as exc:
        raise InputError(
            f"target.points: expected a target with usable moments, got {exc}"
        ) from None
    try:
        features.bind(m, 1.0 / float(plane[2])).evaluate(m, plane)
    except LegvsError as exc:
        raise InputError(
            f"features.set: expected features defined at the desired pose, got {exc}"
        ) from None


def check_visibility(
    margin_px: float | None, target: Target, T_oc_star: pin.SE3, intrinsics: Intrinsics
) -> None:
    """The visibility guard's margin must be one the goal image keeps: a goal closer to the
    border would make the guard hold the camera back from it (``legvs.control.visibility``).

    Raises:
        InputError: ``control.visibility_margin: expected ... at most N px ...``.
    """
    if margin_px is None:
        return
    uv = intrinsics.to_pixels(project(transform_points(T_oc_star.inverse(), target.points_3d)))
    keeps = float(min(uv[:, 0].min(), intrinsics.width - uv[:, 0].max(),
                      uv[:, 1].min(), intrinsics.height - uv[:, 1].max()))  # fmt: skip
    if margin_px > keeps:
        raise InputError(
            f"control.visibility_margin: expected a margin the goal image keeps (at most "
            f"{max(keeps, 0.0):.1f} px from the border), got {margin_px:g}"
        )


#: Plate beyond the farthest point a view sees [m] (what the camera may see between views).
PLATE_SLACK = 0.05
#: Largest automatic plate margin [m] (a view that reaches the horizon is not coverable).
MAX_PLATE_MARGIN = 2.0


def plate_margin_needed(target: Target, intrinsics: Intrinsics, poses: list[pin.SE3]) -> float:
    """The plate margin [m] around ``target.extent()`` that covers everything the camera sees
    from each of ``poses`` (camera in the target frame), plus :data:`PLATE_SLACK`.

    Each image corner's ray is cut with the target's plane ``z = 0``; a ray that misses it
    (the view reaches the horizon) asks for :data:`MAX_PLATE_MARGIN`.
    """
    lo, hi = target.extent()
    need = 0.0
    for T in poses:
        view = plane_view(intrinsics, T)
        if view is None:
            return MAX_PLATE_MARGIN
        seen = view[:4]  # the image corners
        need = max(need, float(np.max(np.r_[lo - seen.min(axis=0), seen.max(axis=0) - hi])))
    return float(min(MAX_PLATE_MARGIN, max(0.0, need) + PLATE_SLACK))


def plane_view(intrinsics: Intrinsics, T_oc: pin.SE3) -> np.ndarray | None:
    """``(5, 2)`` points of the plane ``z = 0`` [m] that the image's four corners and its
    centre see from ``T_oc`` (camera in the target frame); None when a ray misses it."""
    w, h = intrinsics.width, intrinsics.height
    uv = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5],
                   [intrinsics.u0, intrinsics.v0]])  # fmt: skip
    rays = np.c_[intrinsics.to_normalized(uv), np.ones(5)] @ T_oc.rotation.T
    o = T_oc.translation
    if np.any(rays[:, 2] <= 1e-9) or o[2] >= 0:
        return None
    return o[:2] + rays[:, :2] * (-o[2] / rays[:, 2])[:, None]


def sees_poster(target: Target, intrinsics: Intrinsics, T_oc: pin.SE3) -> bool:
    """True when the image centre sees the poster of a scene from ``T_oc``."""
    seen = plane_view(intrinsics, T_oc)
    lo, hi = target.extent()
    return seen is not None and bool(np.all((seen[4] > lo) & (seen[4] < hi)))


def check_covers(target: Target, intrinsics: Intrinsics, T_oc_star: pin.SE3) -> None:
    """A scene's poster must fill the camera's view at the goal (its goal image is all
    poster, so what the weight sees at the goal is the scene, not the plate).

    Raises:
        InputError: ``target.width: expected a poster that covers the view at the goal ...``.
    """
    seen = plane_view(intrinsics, T_oc_star)
    lo, hi = target.extent()
    if seen is None:
        raise InputError("desired: expected a goal that looks at the poster, got a view "
                         "that reaches the horizon")  # fmt: skip
    short = float(np.max(np.r_[lo - seen[:4].min(axis=0), seen[:4].max(axis=0) - hi]))
    if short > 0:
        size = hi - lo
        raise InputError(
            f"target.width: expected a poster that covers the camera's view at the goal (the "
            f"view reaches {short:.3f} m beyond its edge), got a poster of "
            f"{size[0]:.3f} x {size[1]:.3f} m"
        )


def check_plate(target: Target, margin: float, needed: float) -> None:
    """A dense target needs the plate all around it in the goal view: its grey-level
    measurement takes a dark edge inside the frame for ink, and the goal is taught from
    that view. (Elsewhere a plate edge that reaches the image border is left out.)

    Args:
        target: The target.
        margin: The plate margin set [m].
        needed: :func:`plate_margin_needed` of the goal view [m].

    Raises:
        InputError: ``target.plate_margin`` below what the goal view needs.
    """
    if target.dense and margin < needed - 1e-9:
        raise InputError(
            f"target.plate_margin: expected at least {needed:.3f} m (the plate must fill the "
            f"camera's view at the goal for a dense target), got {margin:g} (leave the key "
            "out to size the plate to the goal and start views)"
        )
