"""Shared fixtures: generic targets and tilted camera poses (fixed seeds)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before any test module imports mujoco
# Shared helpers live in tests/helpers.py, importable as ``helpers`` under every import mode.
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
