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
from typing import TYPE_CHECKING, Any

from legvs.errors import DegenerateError, InputError, LegvsError, TargetLost

__version__ = "0.1.0"

if TYPE_CHECKING:  # the same names, for type checkers and IDEs (imported lazily below)
    from legvs.camera.calibration import Calibration, from_camera_info, load_calibration
    from legvs.camera.intrinsics import Intrinsics
    from legvs.control.law import AdaptiveGain, ServoLaw
    from legvs.control.visibility import VisibilityGuard
    from legvs.features import FEATURE_SETS, FeatureSet, FeatureValue, make_feature_set
    from legvs.loop.runner import RunConfig, run_loop, simulate_arm, simulate_kinematic, teach
    from legvs.loop.step import Goal, ServoStep
    from legvs.loop.trajectory import Trajectory
    from legvs.moments import (
        Moments,
        image_moments,
        legendre_from_geometric,
        moment_interaction,
        points_moments,
        polygon_moments,
    )
    from legvs.moments.photometric import BorderWeight, weighted_moments
    from legvs.output.rerun import RerunLog, RerunServoSink
    from legvs.real.bridge import BridgeConfig, ZenohBridge
    from legvs.real.rosbag import BagRecorder, bag_calibration, bag_frames
    from legvs.real.servo import Servo
    from legvs.robot.assets import robot_description
    from legvs.runs.build import prepare
    from legvs.runs.execute import execute
    from legvs.scenario.spec import Scenario
    from legvs.scenario.spec import load as load_scenario
    from legvs.sim.base import BACKENDS, Backend
    from legvs.sim.gl import use_gl
    from legvs.sim.kinematic import FreeFlyingCamera
    from legvs.sim.models import T_WO_DEFAULT, CameraModel, TargetModel
    from legvs.sim.mujoco import make_eye_in_hand
    from legvs.targets import (
        QUADRILATERAL,
        SQUARE,
        TARGET_KINDS,
        PointsTarget,
        RegionTarget,
        SceneTarget,
        Target,
        desired_pose,
        make_target,
        offset_pose,
    )

#: The public names (a test checks them against the lazy table below).
__all__ = [
    "BACKENDS",
    "FEATURE_SETS",
    "QUADRILATERAL",
    "SQUARE",
    "TARGET_KINDS",
    "T_WO_DEFAULT",
    "AdaptiveGain",
    "Backend",
    "BagRecorder",
    "BorderWeight",
    "BridgeConfig",
    "Calibration",
    "CameraModel",
    "DegenerateError",
    "FeatureSet",
    "FeatureValue",
    "FreeFlyingCamera",
    "Goal",
    "InputError",
    "Intrinsics",
    "LegvsError",
    "Moments",
    "PointsTarget",
    "RegionTarget",
    "RerunLog",
    "RerunServoSink",
    "RunConfig",
    "Scenario",
    "SceneTarget",
    "Servo",
    "ServoLaw",
    "ServoStep",
    "Target",
    "TargetLost",
    "TargetModel",
    "Trajectory",
    "VisibilityGuard",
    "ZenohBridge",
    "__version__",
    "bag_calibration",
    "bag_frames",
    "desired_pose",
    "execute",
    "from_camera_info",
    "image_moments",
    "legendre_from_geometric",
    "load_calibration",
    "load_scenario",
    "make_eye_in_hand",
    "make_feature_set",
    "make_target",
    "moment_interaction",
    "offset_pose",
    "points_moments",
    "polygon_moments",
    "prepare",
    "robot_description",
    "run_loop",
    "simulate_arm",
    "simulate_kinematic",
    "teach",
    "use_gl",
    "weighted_moments",
]

_EXPORTS: dict[str, str] = {
    # targets
    "Target": "legvs.targets",
    "PointsTarget": "legvs.targets",
    "RegionTarget": "legvs.targets",
    "SceneTarget": "legvs.targets",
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
    "BorderWeight": "legvs.moments.photometric",
    "weighted_moments": "legvs.moments.photometric",
    "FeatureSet": "legvs.features",
    "FeatureValue": "legvs.features",
    "FEATURE_SETS": "legvs.features",
    "make_feature_set": "legvs.features",
    # control and the loop
    "ServoLaw": "legvs.control.law",
    "AdaptiveGain": "legvs.control.law",
    "VisibilityGuard": "legvs.control.visibility",
    "RunConfig": "legvs.loop.runner",
    "Goal": "legvs.loop.step",
    "ServoStep": "legvs.loop.step",
    "teach": "legvs.loop.runner",
    "run_loop": "legvs.loop.runner",
    "simulate_kinematic": "legvs.loop.runner",
    "simulate_arm": "legvs.loop.runner",
    "Trajectory": "legvs.loop.trajectory",
    # backends and models
    "Backend": "legvs.sim.base",
    "BACKENDS": "legvs.sim.base",
    "FreeFlyingCamera": "legvs.sim.kinematic",
    "CameraModel": "legvs.sim.models",
    "TargetModel": "legvs.sim.models",
    "T_WO_DEFAULT": "legvs.sim.models",
    "make_eye_in_hand": "legvs.sim.mujoco",
    "use_gl": "legvs.sim.gl",
    "robot_description": "legvs.robot.assets",
    "Intrinsics": "legvs.camera.intrinsics",
    # scenarios and experiments
    "Scenario": "legvs.scenario.spec",
    "load_scenario": "legvs.scenario.spec:load",
    "prepare": "legvs.runs.build",
    "execute": "legvs.runs.execute",
    # real cameras
    "Servo": "legvs.real.servo",
    "Calibration": "legvs.camera.calibration",
    "load_calibration": "legvs.camera.calibration",
    # ROS 2 and Rerun
    "from_camera_info": "legvs.camera.calibration",
    "BagRecorder": "legvs.real.rosbag",
    "bag_frames": "legvs.real.rosbag",
    "bag_calibration": "legvs.real.rosbag",
    "BridgeConfig": "legvs.real.bridge",
    "ZenohBridge": "legvs.real.bridge",
    "RerunLog": "legvs.output.rerun",
    "RerunServoSink": "legvs.output.rerun",
}


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'legvs' has no attribute {name!r}")
    module, _, attr = _EXPORTS[name].partition(":")
    value = getattr(importlib.import_module(module), attr or name)
    globals()[name] = value  # later lookups skip __getattr__
    return value


def __dir__() -> list[str]:
    return __all__
