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
import math
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from legvs.errors import InputError
from legvs.features.registry import FEATURE_SETS
from legvs.sim.scene import HAND_EYE_DEFAULT, T_WO_DEFAULT

BACKENDS: tuple[str, ...] = ("kinematic", "mujoco")
SHAPES: tuple[str, ...] = ("square", "quadrilateral", "custom")


def opt(
    default: Any,
    doc: str,
    *,
    choices: tuple[str, ...] | None = None,
    check: Callable[[Any], bool] | None = None,
    expected: str = "",
) -> Any:
    """A schema field: default, one-line doc, and an optional choice list or range check."""
    meta = {"doc": doc, "choices": choices, "check": check, "expected": expected}
    if isinstance(default, Mapping | list) or dataclasses.is_dataclass(default):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def positive(v: float) -> bool:
    return v > 0


def non_negative(v: float) -> bool:
    return v >= 0


@dataclass(frozen=True)
class PoseSpec:
    """A pose: translation [m], then roll-pitch-yaw ``Rz(yaw) Ry(pitch) Rx(roll)`` [deg]."""

    translation: tuple[float, float, float] = opt((0.0, 0.0, 0.0), "translation [m]")
    rpy_deg: tuple[float, float, float] = opt((0.0, 0.0, 0.0), "roll, pitch, yaw [deg]")

    @classmethod
    def of(cls, T: pin.SE3) -> PoseSpec:
        """The spec of a pose (rpy rounded to 1e-9 deg)."""
        rpy = np.round(np.degrees(pin.rpy.matrixToRpy(T.rotation)), 9) + 0.0
        return cls(tuple(float(x) for x in T.translation), tuple(float(x) for x in rpy))

    def se3(self) -> pin.SE3:
        R = pin.rpy.rpyToMatrix(*np.radians(self.rpy_deg))
        return pin.SE3(R, np.array(self.translation, dtype=float))


@dataclass(frozen=True)
class RobotSpec:
    """The arm (``mujoco`` backend)."""

    name: str = opt("ur5", "example-robot-data arm", choices=("ur5",))
    urdf: str | None = opt(None, "other URDF, relative to example-robot-data's robots/ folder")
    tool_frame: str | None = opt(None, "tool frame of that URDF (the camera mount)")
    q_home: tuple[float, ...] | None = opt(
        None, "joint angles seeding the IK [rad] (default: the arm's, or mid-limits)"
    )
    mode: str = opt(
        "dynamic", "simulate the arm's dynamics or integrate q", choices=("dynamic", "kinematic")
    )
    timestep: float = opt(
        0.002, "physics step [s]", check=lambda v: 0 < v <= 0.01, expected="a step in (0, 0.01] s"
    )
    armature: float = opt(
        0.1, "joint armature [kg m^2]", check=non_negative, expected="a value >= 0"
    )
    damping: float = opt(
        0.5, "joint viscous damping [N m s/rad]", check=non_negative, expected="a value >= 0"
    )
    kv_scale: float = opt(
        1.0, "factor on the velocity actuators' gains", check=positive, expected="a positive factor"
    )
    gravity_compensation: bool = opt(True, "cancel gravity on the arm (its controller would)")


@dataclass(frozen=True)
class CameraSpec:
    """The camera (both backends)."""

    resolution: tuple[int, int] = opt(
        (640, 480),
        "[width, height] [pixel]",
        check=lambda v: 16 <= min(v) and max(v) <= 4096,
        expected="[width, height] between 16 and 4096",
    )
    fovy_deg: float = opt(
        75.0,
        "vertical field of view [deg]",
        check=lambda v: 1 < v < 170,
        expected="an angle in (1, 170) deg",
    )
    rate_hz: float = opt(
        30.0,
        "frame (control) rate [Hz]",
        check=lambda v: 1 <= v <= 1000,
        expected="a rate in [1, 1000] Hz",
    )
    hand_eye: PoseSpec = opt(
        PoseSpec.of(HAND_EYE_DEFAULT), "camera (vision frame) in the tool frame"
    )


@dataclass(frozen=True)
class TargetSpec:
    """The planar target, on the plane z = 0 of its frame (z into the plate)."""

    shape: str = opt("quadrilateral", "the paper's targets, or custom points", choices=SHAPES)
    kind: str = opt(
        "points", "dots (discrete moments) or a filled polygon", choices=("points", "region")
    )
    points: tuple[tuple[float, float], ...] | None = opt(
        None, "[[x, y], ...] [m] when shape is custom (dot centres or polygon vertices)"
    )
    dot_radius: float = opt(
        0.02, "dot radius [m] (mujoco)", check=positive, expected="a positive radius"
    )
    pose: PoseSpec = opt(PoseSpec.of(T_WO_DEFAULT), "target frame in the world (mujoco)")


@dataclass(frozen=True)
class DesiredSpec:
    """The goal: parallel to the target at ``depth``, centred, then offset like a start."""

    depth: float = opt(0.5, "Z* [m]", check=positive, expected="a positive depth")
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
class ControlSpec:
    """The servo law and the stopping rules."""

    gain: float | dict[str, float] = opt(
        0.5, "lambda [1/s], or {l0, linf, slope} for the adaptive gain"
    )
    interaction: str = opt("mean", "which L^", choices=("current", "desired", "mean"))
    pseudo_inverse: str = opt("damped", "pseudo-inverse of L^", choices=("damped", "truncated"))
    damping: float = opt(
        0.0, "mu of the damped inverse", check=non_negative, expected="a value >= 0"
    )
    max_linear: float | None = opt(
        None, "|v| limit [m/s]", check=positive, expected="a positive limit or null"
    )
    max_angular: float | None = opt(
        None, "|w| limit [rad/s]", check=positive, expected="a positive limit or null"
    )
    max_iterations: int = opt(1500, "iteration budget", check=positive, expected="an integer >= 1")
    feature_tol: float = opt(
        1e-6, "converged when |s - s*| is below", check=positive, expected="a positive tolerance"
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
        100.0,
        "diverged when |e| exceeds this times its start",
        check=lambda v: v > 1,
        expected="a factor > 1",
    )
    goal_translation_tol: float | None = opt(
        None,
        "false_equilibrium when |s - s*| < feature_tol this far [m] or more from the goal ...",
        check=positive,
        expected="a positive tolerance or null (backend default: 0.001 kinematic, 0.005 mujoco)",
    )
    goal_rotation_tol: float | None = opt(
        None,
        "... or this [deg] (docs/statuses.md)",
        check=positive,
        expected="a positive tolerance or null (backend default: 0.1 kinematic, 0.5 mujoco)",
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
        "Gaussian noise on the rendered grey levels (mujoco)",
        check=non_negative,
        expected="a standard deviation >= 0",
    )
    seed: int = opt(0, "seed of every random draw")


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
        check=lambda v: min(v) >= 0,
        expected="ranges >= 0",
    )
    rotation_range_deg: tuple[float, float, float] = opt(
        (15.0, 15.0, 30.0),
        "+- offset of start.rpy_deg per axis [deg]",
        check=lambda v: min(v) >= 0,
        expected="ranges >= 0",
    )
    success_translation_m: float = opt(
        0.005,
        "a run counts as converged within this final distance [m] ...",
        check=positive,
        expected="a positive distance",
    )
    success_rotation_deg: float = opt(
        0.5, "... and this final rotation [deg]", check=positive, expected="a positive angle"
    )


@dataclass(frozen=True)
class Scenario:
    """A complete run description."""

    name: str = opt("", "name in outputs (default: the file name)")
    description: str = opt("", "free text")
    backend: str = opt("mujoco", "simulator", choices=BACKENDS)
    robot: RobotSpec = opt(RobotSpec(), "the arm")
    camera: CameraSpec = opt(CameraSpec(), "the camera")
    target: TargetSpec = opt(TargetSpec(), "the target")
    desired: DesiredSpec = opt(DesiredSpec(), "the desired camera pose")
    start: StartSpec = opt(StartSpec(), "the start")
    features: FeaturesSpec = opt(FeaturesSpec(), "the features")
    control: ControlSpec = opt(ControlSpec(), "the control law")
    noise: NoiseSpec = opt(NoiseSpec(), "image noise")
    output: OutputSpec = opt(OutputSpec(), "outputs")
    sweep: SweepSpec = opt(SweepSpec(), "random starts for legvs sweep")


# -- parsing ------------------------------------------------------------------------------
def _type_name(tp: Any) -> str:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join("null" if a is type(None) else _type_name(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0])}"
        return f"a list of {len(args)} {_type_name(args[0])}s"
    if origin is dict:
        return "a mapping"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {float: "number", int: "integer", bool: "boolean", str: "string"}.get(tp, str(tp))


def _fail(path: str, expected: str, got: object) -> InputError:
    return InputError(f"{path}: expected {expected}, got {got!r}")


def _convert(value: Any, tp: Any, path: str) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None:
            if type(None) in args:
                return None
            raise _fail(path, _type_name(tp), value)
        options = [a for a in args if a is not type(None)]
        if isinstance(value, Mapping):  # a mapping picks the mapping branch (gain)
            options = [a for a in options if typing.get_origin(a) is dict] or options
        else:
            options = [a for a in options if typing.get_origin(a) is not dict] or options
        return _convert(value, options[0], path)
    if dataclasses.is_dataclass(tp):
        return parse_section(tp, value, path)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise _fail(path, "a mapping", value)
        return dict(value)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise _fail(path, _type_name(tp), value)
        if len(args) == 2 and args[1] is Ellipsis:
            item_types = [args[0]] * len(value)
        else:
            if len(value) != len(args):
                raise _fail(path, _type_name(tp), value)
            item_types = list(args)
        return tuple(
            _convert(v, t, f"{path}[{i}]")
            for i, (v, t) in enumerate(zip(value, item_types, strict=True))
        )
    if tp is float:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise _fail(path, "a finite number", value)
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(path, "an integer", value)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise _fail(path, "true or false", value)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise _fail(path, "a string", value)
        return value
    raise TypeError(f"unsupported schema type {tp!r}")  # a bug in the schema, not user input


def parse_section(cls: type, data: Any, path: str = "") -> Any:
    """Build the dataclass ``cls`` from a mapping, checking keys, types, choices, ranges."""
    where = path or "scenario"
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise _fail(where, "a mapping", data)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else str(unknown[0])
        raise InputError(f"{key}: expected one of {sorted(fields)}, got unknown key {unknown[0]!r}")
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, f in fields.items():
        if name not in data:
            continue
        key = f"{path}.{name}" if path else name
        value = _convert(data[name], hints[name], key)
        meta = f.metadata
        if meta.get("choices") and value not in meta["choices"]:
            raise _fail(key, f"one of {list(meta['choices'])}", value)
        if meta.get("check") and value is not None and not meta["check"](value):
            raise _fail(key, meta["expected"], data[name])
        kwargs[name] = value
    return cls(**kwargs)


def _check_consistency(sc: Scenario) -> None:
    """Rules that involve several keys."""
    t = sc.target
    if t.shape == "custom":
        if t.points is None:
            raise _fail("target.points", "a list of [x, y] when target.shape is custom", None)
        n_min = 3 if t.kind == "region" else 1
        if len(t.points) < n_min:
            raise _fail("target.points", f"at least {n_min} points for kind {t.kind}", t.points)
    elif t.points is not None:
        raise _fail("target.points", "null unless target.shape is custom", t.points)
    if isinstance(sc.control.gain, dict):
        keys = {"l0", "linf", "slope"}
        if set(sc.control.gain) != keys:
            raise _fail(
                "control.gain", f"a number or a mapping with keys {sorted(keys)}", sc.control.gain
            )
        g = sc.control.gain
        if not (
            isinstance(g["l0"], int | float)
            and isinstance(g["linf"], int | float)
            and isinstance(g["slope"], int | float)
            and g["l0"] > g["linf"] > 0
            and g["slope"] > 0
        ):
            raise _fail("control.gain", "l0 > linf > 0 and slope > 0", g)
    elif sc.control.gain <= 0:
        raise _fail("control.gain", "a positive number", sc.control.gain)
    if (sc.control.translation_tol is None) != (sc.control.rotation_tol is None):
        raise _fail(
            "control.translation_tol/rotation_tol",
            "both set or both null",
            (sc.control.translation_tol, sc.control.rotation_tol),
        )
    if sc.start.joints is not None and sc.backend != "mujoco":
        raise _fail("start.joints", "null for the kinematic backend (give a pose)", sc.start.joints)
    if (sc.robot.urdf is None) != (sc.robot.tool_frame is None):
        raise _fail(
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
    return sc


def set_key(data: dict[str, Any], assignment: str) -> None:
    """Apply one ``key.path=value`` override (value parsed as YAML) to a raw mapping."""
    if "=" not in assignment:
        raise InputError(f"--set: expected key.path=value, got {assignment!r}")
    path, text = assignment.split("=", 1)
    keys = path.strip().split(".")
    node = data
    for k in keys[:-1]:
        child = node.setdefault(k, {})
        if not isinstance(child, dict):
            raise InputError(f"--set {path}: expected {k} to be a mapping, got {child!r}")
        node = child
    try:
        node[keys[-1]] = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InputError(f"--set {path}: expected a YAML value, got {text!r} ({exc})") from None


def load(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """Read, override (``key.path=value``), parse and validate a scenario file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"{path}: expected a readable scenario file, got {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: expected valid YAML, got a syntax error: {exc}") from None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping at the top level, got {data!r}")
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
    """The reference table of every key (``docs/scenarios.md`` embeds it)."""
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]

    def walk(cls: type, prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            key = f"{prefix}{f.name}"
            tp = hints[f.name]
            if dataclasses.is_dataclass(tp) and tp is not PoseSpec:
                walk(tp, key + ".")
                continue
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            if dataclasses.is_dataclass(default):
                default = to_mapping(default)  # type: ignore[arg-type]
            doc = f.metadata.get("doc", "")
            if f.metadata.get("choices"):
                doc += " (" + " \\| ".join(f"`{c}`" for c in f.metadata["choices"]) + ")"
            shown = yaml.safe_dump(to_plain(default), default_flow_style=True).strip()
            shown = shown.removesuffix("...").strip()
            lines.append(f"| `{key}` | {_type_name(tp)} | `{shown}` | {doc} |")

    walk(Scenario, "")
    return "\n".join(lines) + "\n"


def to_plain(v: Any) -> Any:
    """Tuples to lists, recursively (for YAML output)."""
    if isinstance(v, tuple | list):
        return [to_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: to_plain(x) for k, x in v.items()}
    return v
