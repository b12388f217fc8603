"""The scenario's camera: its calibration file resolved and read once, its intrinsics and
the MuJoCo camera that renders it.

A calibration file named by ``camera.calibration`` is read once per file version
(:func:`read_calibration`, keyed by path, size and modification time), whichever of
validation, preparation and the backend asks for it.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import Protocol

from legvs.camera.calibration import Calibration, load_calibration, mujoco_camera
from legvs.camera.intrinsics import Intrinsics


class CameraSection(Protocol):
    """What these functions read of a scenario's ``camera`` section
    (:class:`legvs.scenario.spec.CameraSpec`)."""

    resolution: tuple[int, int]
    fovy_deg: float
    calibration: str | None


@functools.lru_cache(maxsize=16)
def _read(path: str, size: int, mtime_ns: int) -> Calibration:
    return load_calibration(path)


def read_calibration(path: str | Path) -> Calibration:
    """The calibration in ``path``, read once per version of the file.

    Raises:
        InputError: as :func:`legvs.camera.calibration.load_calibration`.
    """
    try:
        st = os.stat(path)
    except OSError:
        return load_calibration(path)  # its own message: missing, unreadable
    return _read(str(path), st.st_size, st.st_mtime_ns)


def camera_intrinsics(camera: CameraSection) -> Intrinsics:
    """The intrinsics of a scenario's camera: its calibration file's, or MuJoCo's from
    ``resolution`` and ``fovy_deg``."""
    if camera.calibration is None:
        return Intrinsics.from_fovy(*camera.resolution, camera.fovy_deg)
    return read_calibration(camera.calibration).intrinsics()


def camera_geometry(camera: CameraSection) -> tuple[int, int, float]:
    """``(width, height, fovy_deg)`` of a scenario's simulated (MuJoCo) camera."""
    if camera.calibration is None:
        return camera.resolution[0], camera.resolution[1], camera.fovy_deg
    return mujoco_camera(read_calibration(camera.calibration))
