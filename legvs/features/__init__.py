"""Visual features from image moments: values ``s`` and interaction matrices ``L_s``.

Names are imported on first use, so ``import legvs.features.registry`` (listing the sets)
loads no kernel.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "FEATURE_SETS": "legvs.features.registry",
    "make_feature_set": "legvs.features.registry",
    "FeatureSet": "legvs.features.base",
    "FeatureValue": "legvs.features.base",
    "wrap_angle": "legvs.features.base",
    "GeometricFeatures": "legvs.features.geometric",
    "LegendreFeatures": "legvs.features.legendre",
    "LegendrePaperFeatures": "legvs.features.legendre",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'legvs.features' has no attribute {name!r}")
