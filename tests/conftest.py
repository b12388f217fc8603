"""Shared fixtures: generic targets and tilted camera poses (fixed seeds)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before any test module imports mujoco

import numpy as np
import pinocchio as pin
import pytest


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


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
