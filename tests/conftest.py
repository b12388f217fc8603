"""Shared fixtures: generic targets and tilted camera poses (fixed seeds)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before any test module imports mujoco
# The suite is one long workload (and its subprocesses with it): every kernel compiles at its
# first call, as a long study would want. The default ("auto", a kernel runs as Python until
# compiling pays) has its own tests (tests/core/test_kernel.py, tests/cli/test_first_run.py).
os.environ.setdefault("LEGVS_JIT", "eager")
# Shared helpers live in tests/helpers.py, importable as ``helpers`` under every import mode.
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
