"""Feature sets by name, built from plain option dictionaries (scenarios, JSON requests).

The registry names each set's class by its import path, so listing the sets (``--help``,
the scenario schema) compiles and imports nothing.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Mapping
from typing import TYPE_CHECKING

from legvs.errors import InputError, finite_float, quote

if TYPE_CHECKING:
    from legvs.features.base import FeatureSet

#: Feature-set name -> ``"module:Class"`` (imported on first use).
FEATURE_SETS: dict[str, str] = {
    "legendre": "legvs.features.legendre:LegendreFeatures",
    "legendre-paper": "legvs.features.legendre:LegendrePaperFeatures",
    "geometric": "legvs.features.geometric:GeometricFeatures",
    "legendre-redundant": "legvs.features.redundant:LegendreRedundantFeatures",
    "photometric": "legvs.features.photometric:PhotometricFeatures",
    "tchebichef": "legvs.features.tchebichef:TchebichefFeatures",
    "zernike": "legvs.features.zernike:ZernikeFeatures",
}


def feature_set_class(name: str) -> type[FeatureSet]:
    """The class of the set ``name``.

    Raises:
        InputError: for an unknown name, listing the valid ones.
    """
    if not isinstance(name, str) or name not in FEATURE_SETS:
        raise InputError(f"features: expected one of {sorted(FEATURE_SETS)}, got {quote(name)}")
    module, cls = FEATURE_SETS[name].split(":")
    return getattr(importlib.import_module(module), cls)


def option_fields(cls: type[FeatureSet]) -> dict[str, dataclasses.Field]:
    """User-settable options of a feature set class (name -> field)."""
    from legvs.features.base import is_option

    return {f.name: f for f in dataclasses.fields(cls) if is_option(f)}


def make_feature_set(name: str, options: Mapping[str, object] | None = None) -> FeatureSet:
    """Instantiate a feature set by name with validated options.

    Raises:
        InputError: unknown set, unknown option, or an option of the wrong type, with the
            valid choices in the message.
    """
    cls = feature_set_class(name)
    fields = option_fields(cls)
    kwargs: dict[str, object] = {}
    for key, value in (options or {}).items():
        if key not in fields:
            raise InputError(
                f"options.{str(key)[:80]}: expected one of {sorted(fields)} for set {name!r}, "
                f"got {quote(key)}"
            )
        default = fields[key].default
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = finite_float(value, f"options.{key}")  # 10**400: no float holds it
        if type(value) is not type(default):
            raise InputError(
                f"options.{key}: expected {type(default).__name__}, got {quote(value)}"
            )
        if isinstance(value, float):
            finite_float(value, f"options.{key}")
        if isinstance(value, int) and not -(2**63) <= value < 2**63:
            raise InputError(f"options.{key}: expected a 64-bit integer, got {quote(value)}")
        kwargs[key] = value
    return cls(**kwargs)  # type: ignore[arg-type]


def parse_feature_spec(spec: str) -> tuple[str, dict[str, object]]:
    """``"NAME[:key=value[:key=value...]]"`` -> ``(NAME, options)``, values parsed as YAML.

    Lets command lines and sweeps name a set with options, e.g.
    ``geometric:invariants=pxpy`` or ``legendre:rho=0.2:sigma=0.2``.

    Raises:
        InputError: on a malformed spec or an unknown set or option.
    """
    from legvs.core.files import yaml_value

    name, *parts = spec.strip().split(":")
    options: dict[str, object] = {}
    for part in parts:
        key, sep, value = part.partition("=")
        if not sep or not key:
            raise InputError(f"features: expected NAME[:key=value...], got {quote(spec)}")
        options[key.strip()] = yaml_value(value, f"features: {key.strip()[:80]}")
    make_feature_set(name, options)  # validates the name and the options
    return name, options


def format_feature_spec(name: str, options: Mapping[str, object] | None = None) -> str:
    """``(NAME, options)`` -> ``"NAME[:key=value...]"``, the inverse of
    :func:`parse_feature_spec` (how records and tables name a set with its options)."""
    import json

    parts = [name]
    for key, value in (options or {}).items():
        parts.append(f"{key}={value if isinstance(value, str) else json.dumps(value)}")
    return ":".join(parts)
