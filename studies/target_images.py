"""Draw the shipped target images: ``scenarios/images/letter.png``, ``blobs.png``, ``poster.png``.

``letter.png`` is binary (0 / 255): a bold, non-symmetric letter ``R`` with a hole, for
``kind: region`` (dark = target). ``blobs.png`` is a grey-level texture for
``kind: texture``: five anisotropic Gaussian blobs of different darkness, quantized to 16
grey levels (a printer's posterization; it also merges equal jumps into long edges), fading
to white at the border so the plate's white is the zero level. ``poster.png`` is a scene
for ``kind: scene``: 1200 x 900 texels of smooth, non-symmetric content at several scales
(blurred discs, ellipses and bars of random darkness), printed 1.2 m wide: it fills and
overflows the view. Deterministic; run from anywhere: ``python scripts/draw_targets.py``.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

OUT = Path(__file__).resolve().parents[1] / "scenarios" / "images"  # the shipped images


#: Texels per unit of the letter's 160 x 200 design: 4 makes its staircase 0.39 mm at 0.25 m
#: wide, a quarter of a 640x480 pixel at the goal (1.6 mm). At 1 (1.56 mm steps, about a
#: pixel) the rendered steps alias and raise the feature floor.
LETTER_SCALE = 4


def letter(f: int = LETTER_SCALE) -> np.ndarray:
    """``(200 f, 160 f)`` uint8: a black ``R`` on white (binary, no anti-aliasing)."""
    img = np.full((200 * f, 160 * f), 255, np.uint8)
    cv2.putText(
        img, "R", (18 * f, 178 * f), cv2.FONT_HERSHEY_DUPLEX, 6.0 * f, 0, 22 * f, cv2.LINE_8
    )
    return img


def blobs() -> np.ndarray:
    """``(96, 128)`` uint8 grey texture: sum of darkness blobs, 16 levels, white border."""
    v, u = np.mgrid[0:96, 0:128].astype(float)
    dark = np.zeros_like(u)
    for cu, cv, su, sv, rot, a in [
        (40, 38, 14, 8, 0.5, 0.9),
        (86, 30, 9, 9, 0.0, 0.6),
        (78, 66, 18, 7, -0.4, 0.75),
        (34, 70, 7, 11, 0.2, 0.45),
        (62, 48, 5, 5, 0.0, 0.3),
    ]:
        du, dv = u - cu, v - cv
        x = np.cos(rot) * du + np.sin(rot) * dv
        y = -np.sin(rot) * du + np.cos(rot) * dv
        dark += a * np.exp(-0.5 * ((x / su) ** 2 + (y / sv) ** 2))
    dark = np.clip(dark, 0.0, 1.0)
    dark[dark < 0.04] = 0.0  # white margin: exactly the plate's zero level
    grey = 255.0 * (1.0 - np.round(dark * 15) / 15)
    return grey.astype(np.uint8)


def poster(seed: int = 2015) -> np.ndarray:
    """``(900, 1200)`` uint8 grey scene: shapes at three scales, blurred, on a grey ramp."""
    rng = np.random.default_rng(seed)
    H, W = 900, 1200
    v, u = np.mgrid[0:H, 0:W].astype(float)
    dark = 0.15 + 0.1 * (u / W) - 0.05 * (v / H)  # a faint ramp: no flat white anywhere
    img = np.zeros((H, W), np.float32)
    for count, (r0, r1) in ((12, (60, 140)), (40, (20, 60)), (120, (6, 20))):
        for _ in range(count):
            c = (int(rng.integers(0, W)), int(rng.integers(0, H)))
            axes = (int(rng.uniform(r0, r1)), int(rng.uniform(r0, r1) * rng.uniform(0.3, 1.0)))
            level = float(rng.uniform(-0.35, 0.6))
            shape = np.zeros((H, W), np.float32)
            if rng.random() < 0.7:
                cv2.ellipse(shape, c, axes, float(rng.uniform(0, 180)), 0, 360, 1.0, -1)
            else:
                box = cv2.boxPoints(((c[0], c[1]), (2 * axes[0], axes[1] / 2), rng.uniform(0, 180)))
                cv2.fillConvexPoly(shape, box.astype(np.int32), 1.0)
            img += level * shape
    img = cv2.GaussianBlur(img, (0, 0), 3.0)
    dark = np.clip(dark + img, 0.02, 0.95)
    return np.round(255.0 * (1.0 - dark)).astype(np.uint8)


def main(argv: list[str] | None = None) -> int:
    """``python scripts/draw_targets.py``: write the three images."""
    OUT.mkdir(parents=True, exist_ok=True)
    for name, img in (("letter.png", letter()), ("blobs.png", blobs()), ("poster.png", poster())):
        cv2.imwrite(str(OUT / name), img, [cv2.IMWRITE_PNG_COMPRESSION, 9])
        print(f"{OUT / name}: {img.shape[1]}x{img.shape[0]}, {(OUT / name).stat().st_size} bytes")
    return 0
