"""Visual features from image moments: values ``s`` and interaction matrices ``L_s``."""

from legvs.features.base import FeatureSet, FeatureValue, wrap_angle
from legvs.features.geometric import GeometricFeatures
from legvs.features.legendre import LegendreFeatures, LegendrePaperFeatures
from legvs.features.registry import FEATURE_SETS, make_feature_set

__all__ = [
    "FEATURE_SETS",
    "FeatureSet",
    "FeatureValue",
    "GeometricFeatures",
    "LegendreFeatures",
    "LegendrePaperFeatures",
    "make_feature_set",
    "wrap_angle",
]
