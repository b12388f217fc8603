"""The paper's targets (points in metres on the object plane ``z = 0``)."""

from __future__ import annotations

import numpy as np

#: Symmetric target of the paper's simulations: a square of side 0.2 m.
SQUARE = np.array([[-0.1, 0.1], [0.1, 0.1], [0.1, -0.1], [-0.1, -0.1]])

#: Non-symmetric quadrilateral (the text's second point is garbled; this reading is used).
QUADRILATERAL = np.array([[-0.1, 0.1], [0.1, 0.0], [0.35, -0.45], [-0.01, -0.25]])

TARGETS: dict[str, np.ndarray] = {"square": SQUARE, "quadrilateral": QUADRILATERAL}
