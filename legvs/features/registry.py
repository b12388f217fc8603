"""Feature sets by name, built from plain option dictionaries (scenarios, JSON requests)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from legvs.errors import InputError
from legvs.features.base import FeatureSet
from legvs.features.geometric import GeometricFeatures
from legvs.features.legendre import LegendreFeatures, LegendrePaperFeatures

FEATURE_SETS: dict[str, type[FeatureSet]] = {
    "legendre": LegendreFeatures,
    "legendre-paper": LegendrePaperFeatures,
    "geometric": GeometricFeatures,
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
