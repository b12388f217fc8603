"""Planar targets: one type per kind (:class:`Target`), the paper's shapes, and poses.

The registry :data:`TARGET_KINDS` maps a scenario's ``target.kind`` to its type.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from legvs.errors import InputError
from legvs.targets.base import Target
from legvs.targets.points import PointsTarget
from legvs.targets.poses import desired_pose, offset_pose
from legvs.targets.region import RegionTarget
from legvs.targets.scene import SceneTarget
from legvs.targets.spec import QUADRILATERAL, SQUARE, TARGETS, TargetSpec
from legvs.targets.texture import TextureTarget

#: Target kinds by name: the one place that lists them.
TARGET_KINDS: dict[str, type[Target]] = {
    PointsTarget.kind: PointsTarget,
    RegionTarget.kind: RegionTarget,
    TextureTarget.kind: TextureTarget,
    SceneTarget.kind: SceneTarget,
}

#: Other words accepted for a kind (the features JSON's historical ``polygon``).
KIND_ALIASES: dict[str, str] = {"polygon": "region"}


def target_kind(kind: str, key: str = "target.kind") -> type[Target]:
    """The type of a kind (aliases accepted).

    Raises:
        InputError: naming ``key`` and the valid kinds.
    """
    cls = TARGET_KINDS.get(KIND_ALIASES.get(kind, kind)) if isinstance(kind, str) else None
    if cls is None:
        raise InputError(f"{key}: expected one of {sorted(TARGET_KINDS)}, got {kind!r}")
    return cls


def make_target(kind: str, points: npt.ArrayLike, **options: Any) -> Target:
    """A target of ``kind`` (``points``, ``region``, ...) with the kind's options."""
    return target_kind(kind)(np.asarray(points, dtype=float), **options)


__all__ = [
    "KIND_ALIASES",
    "QUADRILATERAL",
    "SQUARE",
    "TARGETS",
    "TARGET_KINDS",
    "PointsTarget",
    "RegionTarget",
    "SceneTarget",
    "Target",
    "TargetSpec",
    "TextureTarget",
    "desired_pose",
    "make_target",
    "offset_pose",
    "target_kind",
]
