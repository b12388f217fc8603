"""Image moments: geometric (points, polygons, images), Legendre, and their interaction matrices."""

from legvs.moments.geometric import (
    Moments,
    central_moments,
    image_moments,
    points_moments,
    polygon_moments,
)
from legvs.moments.interaction import moment_interaction
from legvs.moments.legendre import (
    legendre_coefficients,
    legendre_from_geometric,
    legendre_polynomial,
)

__all__ = [
    "Moments",
    "central_moments",
    "image_moments",
    "legendre_coefficients",
    "legendre_from_geometric",
    "legendre_polynomial",
    "moment_interaction",
    "points_moments",
    "polygon_moments",
]
