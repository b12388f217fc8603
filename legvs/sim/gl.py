"""Which OpenGL platform MuJoCo renders with: an explicit choice, made before MuJoCo loads.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported. Headless off-screen rendering
works with ``egl`` (Mesa's llvmpipe on a machine without a GPU); the interactive viewer
needs ``glfw`` (an EGL context in the same process breaks its window's buffer swaps).
legvs loads MuJoCo with ``egl`` unless ``MUJOCO_GL`` is set (or MuJoCo is loaded already,
:mod:`legvs.core.mj`);
a program that wants another platform calls :func:`use_gl` (or sets the variable) before it
builds an eye-in-hand backend.
"""

from __future__ import annotations

import os
import sys

from legvs.errors import LegvsError

PLATFORMS: tuple[str, ...] = ("egl", "glfw", "osmesa")


def use_gl(platform: str | None = None) -> str:
    """Select MuJoCo's GL platform; returns the one in force.

    Args:
        platform: ``egl``, ``glfw`` or ``osmesa``; None keeps ``$MUJOCO_GL`` when set,
            else ``egl`` (headless).

    Raises:
        LegvsError: when MuJoCo is already loaded with another platform.
    """
    if platform is not None and platform not in PLATFORMS:
        raise LegvsError(f"MUJOCO_GL: expected one of {list(PLATFORMS)}, got {platform!r}")
    current = os.environ.get("MUJOCO_GL")
    wanted = platform or current or "egl"
    if "mujoco" in sys.modules and current != wanted:
        raise LegvsError(
            f"MUJOCO_GL: expected {wanted!r} before MuJoCo is imported, got MuJoCo already "
            f"loaded with {current!r}"
        )
    os.environ["MUJOCO_GL"] = wanted
    return wanted
