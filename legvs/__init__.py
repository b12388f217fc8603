"""legvs: image-moment visual servoing with Legendre and geometric moments.

The public API is flat (``from legvs import simulate_kinematic, PointsTarget, ...``) and
lazy: a name's module is imported when the name is first used, so ``import legvs`` loads
no simulator, plotting library or compiled kernel.

Example:
    >>> from legvs import QUADRILATERAL, PointsTarget, desired_pose, offset_pose
    >>> target = PointsTarget(QUADRILATERAL)
    >>> goal = desired_pose(target, depth=0.5)
    >>> [round(float(x), 3) for x in goal.translation]
    [0.085, -0.15, -0.5]
"""

from __future__ import annotations

import importlib
from typing import Any

from legvs.errors import DegenerateError, InputError, LegvsError, TargetLost  # noqa: F401

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # targets
    "Target": "legvs.targets",
    "PointsTarget": "legvs.targets",
    "RegionTarget": "legvs.targets",
    "TARGET_KINDS": "legvs.targets",
    "make_target": "legvs.targets",
    "SQUARE": "legvs.targets",
    "QUADRILATERAL": "legvs.targets",
    "desired_pose": "legvs.targets",
    "offset_pose": "legvs.targets",
    # moments and features
    "Moments": "legvs.moments",
    "points_moments": "legvs.moments",
    "polygon_moments": "legvs.moments",
    "image_moments": "legvs.moments",
    "moment_interaction": "legvs.moments",
    "legendre_from_geometric": "legvs.moments",
    "FeatureSet": "legvs.features",
    "FeatureValue": "legvs.features",
    "FEATURE_SETS": "legvs.features",
    "make_feature_set": "legvs.features",
    # control and the loop
    "ServoLaw": "legvs.control",
    "AdaptiveGain": "legvs.control",
    "VisibilityGuard": "legvs.visibility",
    "RunConfig": "legvs.runner",
    "Goal": "legvs.runner",
    "teach": "legvs.runner",
    "run_loop": "legvs.runner",
    "simulate_kinematic": "legvs.runner",
    "simulate_arm": "legvs.runner",
    "Trajectory": "legvs.trajectory",
    # backends and models
    "Backend": "legvs.sim.base",
    "BACKENDS": "legvs.sim.base",
    "FreeFlyingCamera": "legvs.sim.kinematic",
    "CameraModel": "legvs.sim.models",
    "TargetModel": "legvs.sim.models",
    "T_WO_DEFAULT": "legvs.sim.models",
    "make_eye_in_hand": "legvs.sim.mujoco",
    "use_gl": "legvs.sim.gl",
    "robot_description": "legvs.assets",
    "Intrinsics": "legvs.camera",
    # scenarios and experiments
    "Scenario": "legvs.scenario",
    "load_scenario": "legvs.scenario:load",
    "prepare": "legvs.experiment",
    "execute": "legvs.experiment",
    # real cameras
    "Servo": "legvs.servo",
    "Calibration": "legvs.calibration",
    "load_calibration": "legvs.calibration",
}

__all__ = sorted(
    [*_EXPORTS, "DegenerateError", "InputError", "LegvsError", "TargetLost", "__version__"]
)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'legvs' has no attribute {name!r}")
    module, _, attr = _EXPORTS[name].partition(":")
    value = getattr(importlib.import_module(module), attr or name)
    globals()[name] = value  # later lookups skip __getattr__
    return value


def __dir__() -> list[str]:
    return __all__
