"""Checks a run would fail on, done before it moves (so ``legvs validate`` catches them).

:func:`check_run` asks the target kind to refuse what no run can use (its
:meth:`~legvs.targets.base.Target.check`: repeated dots, dots that overlap once drawn,
polygons whose edges cross), then :func:`check_goal` evaluates the feature set at the
desired pose with the exact moments of the target (what the free-flying backend measures;
a rendering backend measures them to within the pixel grid), so a set undefined at the goal
(two dots, collinear dots, an isotropic square for ``alpha``) is refused with the key to
change instead of failing once the run starts. The views of the goal and the start and the
plate are checked by the kind too (:meth:`~legvs.targets.base.Target.check_view`,
:meth:`~legvs.targets.base.Target.check_plate`), against :func:`plate_margin_needed`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.core.geometry import plane_parameters, project, transform_points
from legvs.errors import InputError, LegvsError
from legvs.features.base import FeatureSet
from legvs.targets import Target
from legvs.targets.base import plane_view


def check_run(
    features: FeatureSet,
    target: Target,
    renders: bool,
    T_oc_star: pin.SE3,
    intrinsics: Intrinsics,
    visibility_margin: float | None,
) -> None:
    """Everything a run of ``features`` on ``target`` would fail on once started.

    Args:
        renders: Whether the backend draws the target (:meth:`Target.check`).
        T_oc_star: The desired camera pose (target frame).
        visibility_margin: ``control.visibility_margin`` [pixel] or None.

    Raises:
        InputError: naming the key (``target.points``, ``features.set``, ...).
    """
    target.check(renders)
    check_goal(features, target, T_oc_star)
    check_visibility(visibility_margin, target, T_oc_star, intrinsics)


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
