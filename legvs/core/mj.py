"""MuJoCo, as legvs loads it: off-screen with EGL unless the caller chose a platform.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, and its default (GLFW) needs a
display. Every legvs module that uses MuJoCo imports it from here
(``from legvs.core.mj import mujoco``), so a program that builds an eye-in-hand backend
renders headless (EGL: Mesa's llvmpipe without a GPU) unless it set ``MUJOCO_GL`` (or
:func:`legvs.sim.gl.use_gl`) or loaded MuJoCo itself first. Importing legvs modules that
do not render leaves ``MUJOCO_GL`` alone.
"""

from __future__ import annotations

import os
import sys

if "mujoco" not in sys.modules:
    os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco

__all__ = ["mujoco"]
