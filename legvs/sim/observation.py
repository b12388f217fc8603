"""What a backend's camera sees at one instant (the input of the feature sets)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legvs.moments.geometric import Moments


@dataclass(frozen=True)
class Observation:
    """What the camera sees at one instant.

    Attributes:
        xy: ``(N, 2)`` normalized image coordinates of the points / vertices.
        plane: ``(A, B, C)`` of the target plane [1/m].
        moments: Moment table of the observed target.
    """

    xy: np.ndarray
    plane: np.ndarray
    moments: Moments
