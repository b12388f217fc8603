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

if TYPE_CHECKING:  # the names studies and reports use
    from legvs.camera.intrinsics import R_MUJOCO_VISION
    from legvs.core.geometry import plane_parameters
    from legvs.core.kernel import set_jit
    from legvs.core.stats import rate_text, wilson_interval
    from legvs.features.evaluate import conditioning
    from legvs.features.registry import parse_feature_spec
    from legvs.loop.runner import DEFAULT_INTRINSICS, RECORD_L_MAX, desired_state
    from legvs.moments import central_moments
    from legvs.moments.curves import curve_sums, ellipse, fourier_star, superellipse
    from legvs.moments.multipolygon import MultiPolygon
    from legvs.moments.planar import plane_homography, project_plane
    from legvs.moments.raster import RasterTarget, load_grey
    from legvs.output.plots import plot_comparison, plot_run
    from legvs.output.report import summary_markdown as sweep_summary_markdown
    from legvs.real.frames import frames, read_image
    from legvs.runs.basin import BasinPlan, run_basin
    from legvs.runs.basin import cells as basin_cells
    from legvs.runs.basin import summarize as summarize_basin
    from legvs.runs.basin import summary_markdown as basin_summary_markdown
    from legvs.runs.build import replan_start
    from legvs.runs.execute import simulate
    from legvs.runs.jobs import draw_start, read_starts, run_seed
    from legvs.runs.sweep import read_rows as read_sweep_rows
    from legvs.runs.sweep import run_sweep
    from legvs.runs.sweep import summarize as summarize_sweep
    from legvs.scenario.spec import from_mapping as scenario_from_mapping
    from legvs.scenario.spec import schema_markdown as scenario_schema_markdown
    from legvs.sim.scene import target_scene
    from legvs.targets import TARGETS, TextureTarget
    from legvs.targets.printing import (
        PlateTexture,
        exact_texture_target,
        rasterize,
        textured_target,
    )
    from legvs.vision.config import VisionConfig
    from legvs.vision.dense import DenseConfig, area_downsample, dense_moments, grey_levels
    from legvs.vision.segment import detect_region

#: The public names (a test checks them against the lazy table below).
__all__ = [
    "BACKENDS",
    "DEFAULT_INTRINSICS",
    "FEATURE_SETS",
    "QUADRILATERAL",
    "RECORD_L_MAX",
    "R_MUJOCO_VISION",
    "SQUARE",
    "TARGETS",
    "TARGET_KINDS",
    "T_WO_DEFAULT",
    "AdaptiveGain",
    "Backend",
    "BagRecorder",
    "BasinPlan",
    "BorderWeight",
    "BridgeConfig",
    "Calibration",
    "CameraModel",
    "DegenerateError",
    "DenseConfig",
    "FeatureSet",
    "FeatureValue",
    "FreeFlyingCamera",
    "Goal",
    "InputError",
    "Intrinsics",
    "LegvsError",
    "Moments",
    "MultiPolygon",
    "PlateTexture",
    "PointsTarget",
    "RasterTarget",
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
    "TextureTarget",
    "Trajectory",
    "VisibilityGuard",
    "VisionConfig",
    "ZenohBridge",
    "__version__",
    "area_downsample",
    "bag_calibration",
    "bag_frames",
    "basin_cells",
    "basin_summary_markdown",
    "central_moments",
    "conditioning",
    "curve_sums",
    "dense_moments",
    "desired_pose",
    "desired_state",
    "detect_region",
    "draw_start",
    "ellipse",
    "exact_texture_target",
    "execute",
    "fourier_star",
    "frames",
    "from_camera_info",
    "grey_levels",
    "image_moments",
    "legendre_from_geometric",
    "load_calibration",
    "load_grey",
    "load_scenario",
    "make_eye_in_hand",
    "make_feature_set",
    "make_target",
    "moment_interaction",
    "offset_pose",
    "parse_feature_spec",
    "plane_homography",
    "plane_parameters",
    "plot_comparison",
    "plot_run",
    "points_moments",
    "polygon_moments",
    "prepare",
    "project_plane",
    "rasterize",
    "rate_text",
    "read_image",
    "read_starts",
    "read_sweep_rows",
    "replan_start",
    "robot_description",
    "run_basin",
    "run_loop",
    "run_seed",
    "run_sweep",
    "scenario_from_mapping",
    "scenario_schema_markdown",
    "set_jit",
    "simulate",
    "simulate_arm",
    "simulate_kinematic",
    "summarize_basin",
    "summarize_sweep",
    "superellipse",
    "sweep_summary_markdown",
    "target_scene",
    "teach",
    "textured_target",
    "use_gl",
    "weighted_moments",
    "wilson_interval",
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
    # studies and reports: sweeps, basins, rates, rendered probes, dense measurements
    "TARGETS": "legvs.targets",
    "TextureTarget": "legvs.targets",
    "central_moments": "legvs.moments",
    "MultiPolygon": "legvs.moments.multipolygon",
    "RasterTarget": "legvs.moments.raster",
    "load_grey": "legvs.moments.raster",
    "curve_sums": "legvs.moments.curves",
    "ellipse": "legvs.moments.curves",
    "superellipse": "legvs.moments.curves",
    "fourier_star": "legvs.moments.curves",
    "plane_homography": "legvs.moments.planar",
    "project_plane": "legvs.moments.planar",
    "plane_parameters": "legvs.core.geometry",
    "set_jit": "legvs.core.kernel",
    "parse_feature_spec": "legvs.features.registry",
    "conditioning": "legvs.features.evaluate",
    "VisionConfig": "legvs.vision.config",
    "detect_region": "legvs.vision.segment",
    "DenseConfig": "legvs.vision.dense",
    "dense_moments": "legvs.vision.dense",
    "grey_levels": "legvs.vision.dense",
    "area_downsample": "legvs.vision.dense",
    "PlateTexture": "legvs.targets.printing",
    "rasterize": "legvs.targets.printing",
    "textured_target": "legvs.targets.printing",
    "exact_texture_target": "legvs.targets.printing",
    "DEFAULT_INTRINSICS": "legvs.loop.runner",
    "RECORD_L_MAX": "legvs.loop.runner",
    "desired_state": "legvs.loop.runner",
    "R_MUJOCO_VISION": "legvs.camera.intrinsics",
    "target_scene": "legvs.sim.scene",
    "scenario_from_mapping": "legvs.scenario.spec:from_mapping",
    "scenario_schema_markdown": "legvs.scenario.spec:schema_markdown",
    "simulate": "legvs.runs.execute",
    "replan_start": "legvs.runs.build",
    "run_seed": "legvs.runs.jobs",
    "draw_start": "legvs.runs.jobs",
    "read_starts": "legvs.runs.jobs",
    "run_sweep": "legvs.runs.sweep",
    "read_sweep_rows": "legvs.runs.sweep:read_rows",
    "summarize_sweep": "legvs.runs.sweep:summarize",
    "sweep_summary_markdown": "legvs.output.report:summary_markdown",
    "plot_run": "legvs.output.plots",
    "plot_comparison": "legvs.output.plots",
    "BasinPlan": "legvs.runs.basin",
    "run_basin": "legvs.runs.basin",
    "basin_cells": "legvs.runs.basin:cells",
    "summarize_basin": "legvs.runs.basin:summarize",
    "basin_summary_markdown": "legvs.runs.basin:summary_markdown",
    "wilson_interval": "legvs.core.stats",
    "rate_text": "legvs.core.stats",
    "frames": "legvs.real.frames",
    "read_image": "legvs.real.frames",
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
