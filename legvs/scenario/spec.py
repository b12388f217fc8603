"""Scenario files: a YAML schema parsed into frozen dataclasses, validated before running.

One scenario describes a whole run: backend, robot, camera, target, desired and start
poses, feature set, control law, noise and outputs. Every field, its type, default and
meaning is declared once here (``docs/scenarios.md`` is generated from these declarations
by :func:`schema_markdown` and checked against them by the tests).

Errors name the file, the key path, what was expected and what was received::

    scenarios/er2.yaml: control.gain: expected a positive number, got -1
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from legvs.camera.calibration import mujoco_camera
from legvs.control.law import PSEUDO_INVERSES, ServoLaw
from legvs.core.files import file_path, load_yaml_file, yaml_value
from legvs.errors import InputError
from legvs.features.registry import FEATURE_SETS, parse_feature_spec
from legvs.loop.runner import RunConfig
from legvs.robot.assets import ROBOTS
from legvs.scenario.camera import read_calibration
from legvs.scenario.schema import (
    fail,
    non_negative,
    opt,
    parse_section,
    positive,
    quote,
    tagged,
    to_plain,
)
from legvs.scenario.schema import schema_markdown as _schema_markdown
from legvs.sim.base import BACKENDS, backend_plan
from legvs.sim.models import HAND_EYE_DEFAULT, ArmDynamics, CameraModel
from legvs.targets import TARGET_KINDS
from legvs.targets.spec import PoseSpec, TargetSpec
from legvs.vision.config import VisionConfig

# One set of defaults: every default that the runtime objects also have is read from them,
# so a scenario that leaves a key out runs as the Python API does with its defaults.
_RUN, _LAW, _DYN = RunConfig(), ServoLaw(), ArmDynamics()
_CAM, _VISION = CameraModel, VisionConfig()


#: Largest ``control.max_iterations``: a run keeps its whole record in memory.
MAX_ITERATIONS = 1_000_000
#: Peak memory of a run's record per iteration: ``(bytes, bytes per target point)``,
#: measured with tracemalloc on free-flying runs (2.5 kB for 4 points, 5.6 kB for 100).
RECORD_BYTES: tuple[int, int] = (2500, 32)
#: Memory a run's record may take [bytes] (``control.max_iterations`` is checked against it).
RECORD_BUDGET = 2 * 1024**3


#: Largest ``gain x period`` (``control.gain`` or its ``l0`` over ``camera.rate_hz``): the
#: sampled law ``e_{k+1} = (1 - gain dt) e_k`` diverges from 2 on, which a study of the
#: ``diverged`` status may want; from 100 on the first step alone overshoots 99-fold, and a
#: gain near a float's range overflowed the twist ("math domain error").
MAX_GAIN_PERIOD = 100.0


def _plain_name(v: str) -> bool:
    """A name usable as one folder-name component (``runs/<name>-...``)."""
    bad = ("/", "\\", "\0")
    printable = all(c.isprintable() for c in v)  # no newline, tab or other control character
    return len(v) <= 100 and printable and not any(c in v for c in bad) and not v.startswith(".")


@dataclass(frozen=True)
class RobotSpec:
    """The arm (``mujoco`` backend)."""

    name: str = opt("ur5", "example-robot-data arm", choices=tuple(sorted(ROBOTS)))
    urdf: str | None = opt(None, "other URDF, relative to example-robot-data's robots/ folder")
    tool_frame: str | None = opt(None, "tool frame of that URDF (the camera mount)")
    q_home: tuple[float, ...] | None = opt(
        None, "joint angles seeding the IK [rad] (default: the arm's, or mid-limits)"
    )
    mode: str = opt(
        "dynamic", "simulate the arm's dynamics or integrate q", choices=("dynamic", "kinematic")
    )
    timestep: float = opt(
        _DYN.timestep,
        "physics step [s]",
        check=lambda v: 0 < v <= 0.01,
        expected="a step in (0, 0.01] s",
    )
    armature: float = opt(
        _DYN.armature, "joint armature [kg m^2]", check=non_negative, expected="a value >= 0"
    )
    damping: float = opt(
        _DYN.damping,
        "joint viscous damping [N m s/rad]",
        check=non_negative,
        expected="a value >= 0",
    )
    kv_scale: float = opt(
        _DYN.kv_scale,
        "factor on the velocity actuators' gains",
        check=positive,
        expected="a positive factor",
    )
    gravity_compensation: bool = opt(
        _DYN.gravity_compensation, "cancel gravity on the arm (its controller would)"
    )


@dataclass(frozen=True)
class CameraSpec:
    """The camera (both backends)."""

    resolution: tuple[int, int] = opt(
        (_CAM.width, _CAM.height),
        "[width, height] [pixel]",
        check=lambda v: 16 <= min(v) and max(v) <= 4096,
        expected="[width, height] between 16 and 4096",
    )
    fovy_deg: float = opt(
        _CAM.fovy_deg,
        "vertical field of view [deg]",
        check=lambda v: 1 < v < 170,
        expected="an angle in (1, 170) deg",
    )
    supersample: int | None = opt(
        None,
        "render k times larger and area-average to the resolution (mujoco); null: chosen "
        "from the target's finest printed detail at the goal (1 for dots, 2 for polygons, "
        "curves and coarse images, up to 4 for images with texels finer than a pixel)",
        check=lambda v: 1 <= v <= 4,
        expected="an integer in 1..4",
    )
    rate_hz: float = opt(
        round(1.0 / _RUN.dt, 9),
        "frame (control) rate [Hz]",
        check=lambda v: 1 <= v <= 1000,
        expected="a rate in [1, 1000] Hz",
    )
    hand_eye: PoseSpec = opt(
        PoseSpec.of(HAND_EYE_DEFAULT), "camera (vision frame) in the tool frame"
    )
    calibration: str | None = opt(
        None,
        "OpenCV or ROS calibration file, relative to the scenario file (replaces resolution "
        "and fovy_deg; docs/real-robot.md)",
    )


@dataclass(frozen=True)
class DesiredSpec:
    """The goal: parallel to the target at ``depth``, centred, then offset like a start."""

    depth: float = opt(
        0.5, "Z* [m]", check=lambda v: 0 < v <= 100, expected="a depth in (0, 100] m"
    )
    translation: tuple[float, float, float] = opt(
        (0.0, 0.0, 0.0), "offset along the camera axes [m]"
    )
    rpy_deg: tuple[float, float, float] = opt(
        (0.0, 0.0, 0.0), "orbit about the target centroid [deg]"
    )


@dataclass(frozen=True)
class StartSpec:
    """The start: the desired pose orbited about the centroid then translated, or joints."""

    translation: tuple[float, float, float] = opt(
        (0.0, 0.0, 0.0), "along the desired camera's axes [m]"
    )
    rpy_deg: tuple[float, float, float] = opt(
        (0.0, 0.0, 0.0), "orbit about the target centroid [deg]"
    )
    joints: tuple[float, ...] | None = opt(None, "joint angles [rad] instead of a pose (mujoco)")


@dataclass(frozen=True)
class FeaturesSpec:
    """The visual features."""

    set: str = opt("legendre", "feature set", choices=tuple(sorted(FEATURE_SETS)))
    options: dict[str, Any] = opt({}, "set-specific options (docs/features.md)")


@dataclass(frozen=True)
class GainSpec:
    """Adaptive gain ``lambda(|e|) = (l0 - linf) exp(-slope |e| / (l0 - linf)) + linf``."""

    l0: float = opt(4.0, "gain at |e| = 0 [1/s]", check=positive, expected="a positive gain")
    linf: float = opt(
        0.4, "gain as |e| grows [1/s] (< l0)", check=positive, expected="a positive gain"
    )
    slope: float = opt(30.0, "-d lambda / d|e| at 0", check=positive, expected="a positive slope")


@dataclass(frozen=True)
class ControlSpec:
    """The servo law and the stopping rules."""

    gain: float | GainSpec = opt(
        _LAW.gain,
        "lambda [1/s], or {l0, linf, slope} for the adaptive gain",
        check=positive,
        expected="a positive gain",
    )
    interaction: str = opt(_LAW.interaction, "which L^", choices=("current", "desired", "mean"))
    pseudo_inverse: str = opt(
        "damped",
        "pseudo-inverse of L^: damped least squares, truncated SVD, or Levenberg-Marquardt "
        "(the damping scales diag(L^T L))",
        choices=PSEUDO_INVERSES,
    )
    damping: float = opt(
        _LAW.damping, "mu of the damped inverse", check=non_negative, expected="a value >= 0"
    )
    damping_schedule: tuple[tuple[int, float], ...] = opt(
        (),
        "[[k, mu], ...]: from the k-th iteration on the damping is mu (k increasing from 1); "
        "the reference library's photometric example: damping 0.01, [[90, 1.0e-4]] "
        "(Collewet & Marchand 2011, docs/scenes.md)",
        check=lambda v: (
            all(k >= 1 and mu >= 0 for k, mu in v)
            and all(a[0] < b[0] for a, b in itertools.pairwise(v))
        ),
        expected="[[iteration, damping], ...] with iterations increasing from 1, dampings >= 0",
    )
    max_linear: float | None = opt(
        None, "|v| limit [m/s]", check=positive, expected="a positive limit or null"
    )
    max_angular: float | None = opt(
        None, "|w| limit [rad/s]", check=positive, expected="a positive limit or null"
    )
    max_iterations: int = opt(
        _RUN.max_iterations,
        f"iteration budget (at most {MAX_ITERATIONS}; the record holds about "
        f"{RECORD_BYTES[0] / 1000:g} kB + {RECORD_BYTES[1]} B per point each iteration)",
        check=lambda v: 1 <= v <= MAX_ITERATIONS,
        expected=f"an integer in [1, {MAX_ITERATIONS}]",
    )
    feature_tol: float = opt(
        _RUN.feature_tol,
        "converged when |s - s*| is below this (held settle_time); the run also stops when the"
        " error no longer changes (stall_window)",
        check=positive,
        expected="a positive tolerance",
    )
    floor_factor: float = opt(
        _RUN.floor_factor,
        "at a stop, the features are at s* below floor_factor x max(the feature floor measured"
        " at the goal, the error's jitter) (docs/statuses.md; 0: feature_tol alone); it never "
        "stops a run",
        check=lambda v: 0 <= v <= 1000,
        expected="a factor in [0, 1000]",
    )
    settle_time: float | None = opt(
        None,
        "converged once |s - s*| stayed below feature_tol this long [s]; null: at the first "
        "crossing",
        check=lambda v: 0 < v <= 60,
        expected="a time in (0, 60] s or null",
    )
    visibility_margin: float | None = opt(
        None,
        "keep the image this far from the border [px]: move back while the rotation left would"
        " sweep it out (legvs.control.visibility); null: off",
        check=lambda v: 0 <= v <= 1000,
        expected="a margin in [0, 1000] px or null",
    )
    visibility_backoff: float = opt(
        3.0,
        "exponent of the visibility guard's reference an / f^backoff",
        check=lambda v: 1 <= v <= 100,
        expected="an exponent in [1, 100]",
    )
    translation_tol: float | None = opt(
        None,
        "also converged within this [m] ...",
        check=positive,
        expected="a positive tolerance or null",
    )
    rotation_tol: float | None = opt(
        None,
        "... and this [deg] of the desired pose",
        check=positive,
        expected="a positive tolerance or null",
    )
    divergence: float = opt(
        _RUN.divergence,
        "diverged when |e| exceeds this times its start",
        check=lambda v: v > 1,
        expected="a factor > 1",
    )
    goal_translation_tol: float | None = opt(
        _RUN.goal_translation_tol,
        "converged: a run stopped within this [m] of the goal pose ...",
        check=positive,
        expected="a positive tolerance",
    )
    goal_rotation_tol: float | None = opt(
        _RUN.goal_rotation_tol,
        "... and this [deg] (every backend, docs/statuses.md)",
        check=positive,
        expected="a positive tolerance",
    )
    near_goal_tol: tuple[float, float] = opt(
        (_RUN.near_goal_translation_tol, _RUN.near_goal_rotation_tol),
        "[m, deg]: near_goal, a stop at s* beyond the goal tolerance but within these; "
        "false_equilibrium beyond",
        check=lambda v: v[0] > 0 and v[1] > 0,
        expected="[translation, rotation], both positive",
    )
    stall_window: float | None = opt(
        _RUN.stall_window,
        "stop when |s - s*| no longer changes over this many time constants 1/gain (of the "
        "smallest gain; at least 30 iterations); null: never",
        check=lambda v: 0 < v <= 1000,
        expected="a number of time constants in (0, 1000] or null",
    )
    stall_change: float = opt(
        _RUN.stall_change,
        "the relative change of |s - s*| over the stall window below which it no longer changes",
        check=lambda v: 0 < v < 1,
        expected="a relative change in (0, 1)",
    )


@dataclass(frozen=True)
class NoiseSpec:
    """Image noise (seeded)."""

    pixel_sigma: float = opt(
        0.0,
        "Gaussian noise on the points / dot centroids [pixel]",
        check=non_negative,
        expected="a standard deviation >= 0",
    )
    frame_sigma: float = opt(
        0.0,
        "Gaussian noise on the frames' grey levels: rendered (mujoco), or modelled on the "
        "moments of a dense target (kinematic, reports/dense-targets.md)",
        check=non_negative,
        expected="a standard deviation >= 0",
    )
    seed: int = opt(
        0,
        "seed of every random draw",
        check=lambda v: 0 <= v < 2**63,
        expected="an integer in [0, 2^63)",
    )
    lighting: tuple[float, float] = opt(
        (1.0, 0.0),
        "[gain, offset]: a lighting change between the goal image and the run, "
        "g' = gain g + offset on the grey levels of every frame of a scene (kind scene)",
        check=lambda v: v[0] > 0,
        expected="[gain, offset] with a positive gain",
    )


@dataclass(frozen=True)
class VisionSpec:
    """How a rendered (or real) frame is measured (mujoco)."""

    centroid: str = opt(
        _VISION.centroid,
        "dot centroids of the thresholded pixels, or weighted by ink coverage (sub-pixel: "
        "for anti-aliased frames, e.g. camera.supersample >= 2)",
        choices=("weighted", "binary"),
    )
    threshold: float = opt(
        _VISION.threshold,
        "grey level below which a pixel is ink (dots)",
        check=lambda v: 0 < v < 255,
        expected="a grey level in (0, 255)",
    )
    roi: bool = opt(
        False,
        "track a dense target in a region of interest of each frame: faster renders, whose "
        "pixels differ from the full frame's by up to 1 grey level (float32 projection), so "
        "a replay of full frames (legvs detect, Servo) agrees to about 1e-6, not exactly",
    )


@dataclass(frozen=True)
class OutputSpec:
    """What a run writes."""

    directory: str | None = opt(None, "default runs/<scenario>-<features>-<timestamp>/")
    plots: bool = opt(True, "PNG and PDF figures")
    video: bool = opt(False, "MP4 of the camera view and of the arm (mujoco)")


@dataclass(frozen=True)
class SweepSpec:
    """Random starts for ``legvs sweep``: the start pose plus uniform offsets in +-range."""

    translation_range: tuple[float, float, float] = opt(
        (0.1, 0.1, 0.3),
        "+- offset of start.translation per axis [m]",
        check=lambda v: min(v) >= 0 and max(v) <= 100,
        expected="ranges in [0, 100] m",
    )
    rotation_range_deg: tuple[float, float, float] = opt(
        (15.0, 15.0, 30.0),
        "+- offset of start.rpy_deg per axis [deg]",
        check=lambda v: min(v) >= 0 and max(v) <= 180,
        expected="ranges in [0, 180] deg",
    )
    success_translation_m: float | None = opt(
        None,
        "the goal tolerance [m] of the sweep's runs (null: control.goal_translation_tol) ...",
        check=positive,
        expected="a positive distance or null",
    )
    success_rotation_deg: float | None = opt(
        None,
        "... and [deg] (null: control.goal_rotation_tol)",
        check=positive,
        expected="a positive angle or null",
    )


@dataclass(frozen=True)
class Scenario:
    """A complete run description."""

    name: str = opt(
        "",
        "name in outputs (default: the file name)",
        check=_plain_name,
        expected="a name of at most 100 printable characters, no '/' or '\\', no leading '.'",
    )
    description: str = opt("", "free text")
    backend: str = opt("mujoco", "simulator", choices=tuple(BACKENDS))
    robot: RobotSpec = opt(RobotSpec(), "the arm")
    camera: CameraSpec = opt(CameraSpec(), "the camera")
    target: TargetSpec = tagged(
        TARGET_KINDS["points"].spec_type(),
        "the target, on the plane z = 0 of its frame (z into the plate): the keys of its kind",
        tag="kind",
        members={kind: cls.spec_type for kind, cls in TARGET_KINDS.items()},
    )
    desired: DesiredSpec = opt(DesiredSpec(), "the desired camera pose")
    start: StartSpec = opt(StartSpec(), "the start")
    features: FeaturesSpec = opt(FeaturesSpec(), "the features")
    control: ControlSpec = opt(ControlSpec(), "the control law")
    noise: NoiseSpec = opt(NoiseSpec(), "image noise")
    vision: VisionSpec = opt(VisionSpec(), "frame measurement")
    output: OutputSpec = opt(OutputSpec(), "outputs")
    sweep: SweepSpec = opt(SweepSpec(), "random starts for legvs sweep")


# -- parsing ------------------------------------------------------------------------------
def _check_consistency(sc: Scenario) -> None:
    """Rules that involve several keys."""
    t = sc.target  # its kind's own rules were checked as it was read (its spec's check)
    given = t.given_points()
    n_points = 0 if given is None else len(given)
    per_iteration = RECORD_BYTES[0] + RECORD_BYTES[1] * n_points
    if sc.control.max_iterations * per_iteration > RECORD_BUDGET:
        limit = RECORD_BUDGET // per_iteration
        raise fail(
            "control.max_iterations",
            f"at most {limit} iterations for a target of {n_points} points (the record takes "
            f"about {per_iteration} B per iteration, at most {RECORD_BUDGET // 1024**3} GiB)",
            sc.control.max_iterations,
        )
    g = sc.control.gain
    if isinstance(g, GainSpec) and not g.linf < g.l0:
        raise fail("control.gain.linf", f"a gain below l0 = {g.l0:g}", g.linf)
    # A gain near a float's range overflowed the twist: bounded here (MAX_GAIN_PERIOD), so
    # that a scenario that validates runs.
    top, key = (g.l0, "control.gain.l0") if isinstance(g, GainSpec) else (g, "control.gain")
    if not top < MAX_GAIN_PERIOD * sc.camera.rate_hz:
        raise fail(
            key,
            f"a gain below {MAX_GAIN_PERIOD:g} x camera.rate_hz = "
            f"{MAX_GAIN_PERIOD * sc.camera.rate_hz:g} 1/s (the sampled loop diverges from "
            "gain x period >= 2 on; from 100 on its first step overshoots 99-fold)",
            top,
        )
    if (sc.control.translation_tol is None) != (sc.control.rotation_tol is None):
        raise fail(
            "control.translation_tol/rotation_tol",
            "both set or both null",
            (sc.control.translation_tol, sc.control.rotation_tol),
        )
    kind = TARGET_KINDS[t.kind]
    if sc.noise.frame_sigma > 0 and not kind.dense and not backend_plan(sc.backend).renders:
        raise fail(
            "noise.frame_sigma",
            f"0 for a point target on the {sc.backend} backend (frame noise is modelled for "
            "dense targets there; use noise.pixel_sigma)",
            sc.noise.frame_sigma,
        )
    if sc.noise.pixel_sigma > 0 and kind.fills_view:
        raise fail(
            "noise.pixel_sigma",
            f"0 for a {t.kind} (it has no image points; noise.frame_sigma adds grey-level noise)",
            sc.noise.pixel_sigma,
        )
    if tuple(sc.noise.lighting) != (1.0, 0.0) and not kind.fills_view:
        raise fail(
            "noise.lighting",
            "[1, 0] unless the target fills the view (target.kind scene)",
            sc.noise.lighting,
        )
    if sc.start.joints is not None and not backend_plan(sc.backend).joint_starts:
        raise fail(
            "start.joints", f"null for the {sc.backend} backend (give a pose)", sc.start.joints
        )
    if (sc.robot.urdf is None) != (sc.robot.tool_frame is None):
        raise fail(
            "robot.urdf/tool_frame", "both set or both null", (sc.robot.urdf, sc.robot.tool_frame)
        )


def from_mapping(data: Any, source: str = "<scenario>") -> Scenario:
    """Parse and validate a scenario mapping.

    Raises:
        InputError: ``"<source>: key.path: expected ..., got ..."``.
    """
    try:
        sc = parse_section(Scenario, data)
        _check_consistency(sc)
        # Feature-set options are validated by the registry itself.
        from legvs.features.registry import make_feature_set

        try:
            make_feature_set(sc.features.set, sc.features.options)
        except InputError as exc:
            raise InputError(f"features.{exc}") from None
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    if not sc.name:
        sc = dataclasses.replace(sc, name=Path(source).stem if source != "<scenario>" else "run")
    if sc.camera.calibration is not None:  # relative to the scenario file; read to check it
        sc = resolve_calibration(sc, source)
    if getattr(sc.target, "image", None) is not None:  # relative to the scenario file
        path = file_path(sc.target.image, source)  # type: ignore[attr-defined]
        sc = dataclasses.replace(sc, target=dataclasses.replace(sc.target, image=str(path)))
    return sc


def recorded_mapping(data: Any) -> Any:
    """A scenario mapping as a sweep's or a basin map's record holds it, for
    :func:`from_mapping`: its ``target`` section without the keys that only other kinds
    declare (a record of one flat section holds every kind's keys; a kind ignores the others'
    keys). Anything else is returned as it is, for :func:`from_mapping` to refuse."""
    if not isinstance(data, dict) or not isinstance(data.get("target"), dict):
        return data
    target = data["target"]
    name = target.get("kind", "points")
    kind = TARGET_KINDS.get(name) if isinstance(name, str) else None
    if kind is None:
        return data
    own = {f.name for f in dataclasses.fields(kind.spec_type)}
    others = {f.name for k in TARGET_KINDS.values() for f in dataclasses.fields(k.spec_type)}
    kept = {k: v for k, v in target.items() if k in own or k not in others}
    return {**data, "target": kept}


def resolve_calibration(sc: Scenario, source: str) -> Scenario:
    """``sc`` with ``camera.calibration`` made absolute (relative to ``source``'s folder),
    after reading the file (and, for a rendering backend, checking that MuJoCo can render
    it: :func:`mujoco_camera`).

    Raises:
        InputError: ``"<source>: camera.calibration: <file>: <key>: ..."``.
    """
    path = file_path(sc.camera.calibration or "", source)
    try:
        cal = read_calibration(path)
        if backend_plan(sc.backend).renders:  # a renderer draws a centred pinhole
            mujoco_camera(cal)
    except InputError as exc:
        raise InputError(f"{source}: camera.calibration: {exc}") from None
    camera = dataclasses.replace(sc.camera, calibration=str(path.resolve()))
    return dataclasses.replace(sc, camera=camera)


def set_key(data: dict[str, Any], assignment: str) -> None:
    """Apply one ``key.path=value`` override (value parsed as YAML) to a raw mapping."""
    if "=" not in assignment:
        raise InputError(f"--set: expected key.path=value, got {quote(assignment)}")
    path, text = assignment.split("=", 1)
    keys = path.strip().split(".")
    node = data
    for k in keys[:-1]:
        child = node.setdefault(k, {})
        if not isinstance(child, dict):
            raise InputError(f"--set {path}: expected {k} to be a mapping, got {quote(child)}")
        node = child
    node[keys[-1]] = yaml_value(text, f"--set {path}")


def load(
    path: str | Path,
    overrides: Sequence[str] = (),
    *,
    features: str | None = None,
    backend: str | None = None,
    out: str | None = None,
) -> Scenario:
    """Read, override (``key.path=value``), parse and validate a scenario file.

    Args:
        path: The scenario file.
        overrides: ``key.path=value`` assignments (values parsed as YAML), applied in order.
        features: ``NAME[:key=value...]`` replaces ``features.set`` (and its options), as
            ``legvs run --features``.
        backend: Replaces ``backend``; out: replaces ``output.directory``.

    Raises:
        InputError: ``FILE: ...`` for an unreadable, empty or invalid file, naming the key.
    """
    overrides = list(overrides)
    if features:
        name, options = parse_feature_spec(features)
        overrides.append(f"features.set={name}")
        if options:
            overrides.append(f"features.options={json.dumps(options)}")
    if backend:
        overrides.append(f"backend={backend}")
    if out:
        overrides.append(f"output.directory={out}")
    path = Path(path)
    data = load_yaml_file(path, "scenario file")
    if data is None:
        raise InputError(f"{path}: expected a mapping of scenario keys, got an empty file")
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping at the top level, got {quote(data)}")
    for assignment in overrides:
        try:
            set_key(data, assignment)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
    return from_mapping(data, str(path))


def to_mapping(sc: Scenario) -> dict[str, Any]:
    """Plain (YAML-ready) mapping of a scenario: every value resolved, defaults included."""
    return to_plain(dataclasses.asdict(sc))


def schema_markdown() -> str:
    """The reference table of every scenario key (``docs/scenarios.md`` embeds it)."""
    return _schema_markdown(Scenario, leaves=(PoseSpec,))
