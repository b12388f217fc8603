"""Feature sets by name, built from plain option dictionaries (scenarios, JSON requests)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from legvs.errors import InputError
from legvs.features.base import FeatureSet
from legvs.features.geometric import GeometricFeatures
from legvs.features.legendre import LegendreFeatures, LegendrePaperFeatures
from legvs.features.redundant import LegendreRedundantFeatures

FEATURE_SETS: dict[str, type[FeatureSet]] = {
    "legendre": LegendreFeatures,
    "legendre-paper": LegendrePaperFeatures,
    "geometric": GeometricFeatures,
    "legendre-redundant": LegendreRedundantFeatures,
}


def option_fields(cls: type[FeatureSet]) -> dict[str, dataclasses.Field]:
    """User-settable options of a feature set class (name -> field)."""
    bound = {"z_star", "a_star", "alpha_ref", "beta_ref", "angle_ref"}
    return {f.name: f for f in dataclasses.fields(cls) if f.name not in bound}


def make_feature_set(name: str, options: Mapping[str, object] | None = None) -> FeatureSet:
    """Instantiate a feature set by name with validated options.

    Raises:
        InputError: unknown set, unknown option, or an option of the wrong type, with the
            valid choices in the message.
    """
    if name not in FEATURE_SETS:
        raise InputError(f"features: expected one of {sorted(FEATURE_SETS)}, got {name!r}")
    cls = FEATURE_SETS[name]
    fields = option_fields(cls)
    kwargs: dict[str, object] = {}
    for key, value in (options or {}).items():
        if key not in fields:
            raise InputError(
                f"options.{key}: expected one of {sorted(fields)} for set {name!r}, got {key!r}"
            )
        default = fields[key].default
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if type(value) is not type(default):
            raise InputError(f"options.{key}: expected {type(default).__name__}, got {value!r}")
        kwargs[key] = value
    return cls(**kwargs)  # type: ignore[arg-type]


def parse_feature_spec(spec: str) -> tuple[str, dict[str, object]]:
    """``"NAME[:key=value[:key=value...]]"`` -> ``(NAME, options)``, values parsed as YAML.

    Lets command lines and sweeps name a set with options, e.g.
    ``geometric:invariants=pxpy`` or ``legendre:rho=0.2:sigma=0.2``.

    Raises:
        InputError: on a malformed spec or an unknown set or option.
    """
    import yaml

    name, *parts = spec.strip().split(":")
    options: dict[str, object] = {}
    for part in parts:
        key, sep, value = part.partition("=")
        if not sep or not key:
            raise InputError(f"features: expected NAME[:key=value...], got {spec!r}")
        options[key.strip()] = yaml.safe_load(value)
    make_feature_set(name, options)  # validates the name and the options
    return name, options
