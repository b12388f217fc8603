"""Helpers shared by several test modules (generic poses and targets, an independent projection).

Imported as ``helpers`` (``conftest.py`` puts this folder on ``sys.path``), never from another
test module, so that collection works under every pytest import mode.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from legvs.moments import points_moments, polygon_moments


def random_rotation(rng: np.random.Generator, max_deg: float) -> np.ndarray:
    """A rotation of random axis and angle up to ``max_deg``."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return pin.exp3(axis * np.radians(rng.uniform(0.3 * max_deg, max_deg)))


def generic_pose(rng: np.random.Generator, center: np.ndarray, max_deg: float = 40.0) -> pin.SE3:
    """Camera looking at ``center`` (on the plane z = 0) from 0.5-1 m, tilted up to ``max_deg``."""
    R = random_rotation(rng, max_deg)
    depth = rng.uniform(0.5, 1.0)
    offset = rng.uniform(-0.05, 0.05, 3)
    p = np.array([center[0], center[1], 0.0]) - R[:, 2] * depth + offset
    return pin.SE3(R, p)


def random_polygon(rng: np.random.Generator, n: int = 6) -> np.ndarray:
    """A random star-shaped (hence simple) polygon around the origin, CCW, ~0.15 m."""
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.08, 0.2, n)
    return np.c_[r * np.cos(ang), r * np.sin(ang)] + rng.uniform(-0.03, 0.03, 2)


def observe(T_wc: pin.SE3, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent projection: normalized points and plane (A, B, C) of z_w = 0."""
    R, t = T_wc.rotation, T_wc.translation
    P = np.c_[pts, np.zeros(len(pts))]
    Pc = (P - t) @ R  # R^T (P - t)
    xy = Pc[:, :2] / Pc[:, 2:]
    n = R.T @ np.array([0.0, 0.0, 1.0])
    d = n @ (-(R.T @ t))
    return xy, n / d


def moments_of(xy: np.ndarray, kind: str, order: int):
    return points_moments(xy, order) if kind == "points" else polygon_moments(xy, order)


def fd_jacobian(value, T_wc: pin.SE3, h: float = 1e-4) -> np.ndarray:
    """d value(T_wc exp6(t e_j)) / dt at t = 0, Richardson-extrapolated central differences.

    ``value`` returns an array of any shape ``S``; the result has shape ``(*S, 6)``.
    """

    def central(step: float) -> np.ndarray:
        cols = []
        for j in range(6):
            e = np.zeros(6)
            e[j] = step
            fp = value(T_wc * pin.exp6(pin.Motion(e)))
            fm = value(T_wc * pin.exp6(pin.Motion(-e)))
            cols.append((fp - fm) / (2 * step))
        return np.stack(cols, axis=-1)

    return (4 * central(h / 2) - central(h)) / 3


def smooth_poster(rng: np.random.Generator, width: float = 1.2):
    """A :class:`legvs.targets.poster.Poster` of random smooth blobs (600 x 450 texels), not
    quantized: an 8-bit poster's terraces are steps that the image gradient of a pixel
    feature smooths over (about 9 % per-pixel error in ``L_I`` on this poster, against 1 %
    unquantized)."""
    from legvs.targets.poster import Poster

    v, u = np.mgrid[0:450, 0:600].astype(float)
    dark = np.full(u.shape, 0.1)
    for _ in range(80):
        cu, cv = rng.uniform(0, 600), rng.uniform(0, 450)
        s = rng.uniform(6, 25)
        dark += rng.uniform(-0.3, 0.6) * np.exp(-((u - cu) ** 2 + (v - cv) ** 2) / (2 * s * s))
    return Poster(np.clip(dark, 0.0, 1.0), width)


def count_cells(monkeypatch) -> list:
    """Record the key of every sweep cell run from now on (alone or in a batch)."""
    from legvs.runs import sweep, sweep_batch

    calls: list = []
    real = sweep_batch.run_unit  # every cell runs through it

    def counted(unit):
        rows = real(unit)
        calls.extend(sweep._key(r) for r in rows)
        return rows

    monkeypatch.setattr(sweep_batch, "run_unit", counted)
    return calls


#: A short free-flying scenario (converges in about 200 iterations).
TINY: dict = {
    "backend": "kinematic",
    "target": {"shape": "quadrilateral"},
    "start": {"translation": [0.02, 0.0, 0.05], "rpy_deg": [0.0, 0.0, 10.0]},
    "control": {"gain": 2.0, "max_iterations": 400},
    "output": {"plots": False},
    "sweep": {"translation_range": [0.05, 0.05, 0.1], "rotation_range_deg": [10, 10, 20]},
}


def merged(base: dict, changes: dict) -> dict:
    """``base`` with ``changes`` merged in section by section (nested mappings are merged,
    other values replaced): ``merged(LONG, {"control": {...}})`` keeps LONG's other
    control keys."""
    out = dict(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out
