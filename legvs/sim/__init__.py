"""Simulation backends: a free-flying camera (kinematic) and a MuJoCo eye-in-hand arm.

Off-screen rendering is headless by default: ``MUJOCO_GL`` is set to ``egl`` when unset,
before MuJoCo is first imported by :mod:`legvs.sim.scene`.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
