"""The shipped target images are the drawings of ``studies.target_images``."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from legvs import RasterTarget
from studies import target_images

ROOT = Path(__file__).resolve().parents[2]


def test_shipped_images_are_the_drawings():
    for name, img in (("letter.png", target_images.letter()), ("blobs.png", target_images.blobs())):
        shipped = cv2.imread(str(ROOT / "scenarios" / "images" / name), cv2.IMREAD_GRAYSCALE)
        assert np.array_equal(shipped, img), name
    letter = RasterTarget.binary(target_images.letter() / 255.0, 0.2)
    assert 0.1 < letter.weights.mean() < 0.5  # a bold letter
    # the R's hole: a white component not connected to the border
    n, _ = cv2.connectedComponents((target_images.letter() > 127).astype(np.uint8), connectivity=4)
    assert n == 3  # background + hole (+ label 0 for the ink)


def test_the_poster_is_deterministic_and_has_no_flat_white():
    a, b = target_images.poster(), target_images.poster()
    assert np.array_equal(a, b) and a.shape == (900, 1200)
    assert a.max() < 255 and a.min() > 0  # the ramp: darkness clipped to [0.02, 0.95]
