"""MP4 videos of a run: the camera view (detected target and goal drawn over it) and the arm."""

from __future__ import annotations

import os
from pathlib import Path

import cv2

from legvs.records import temporary_path
from legvs.sim.base import Backend
from legvs.sim.observation import Observation

#: The files a :class:`Recorder` writes.
VIDEOS: tuple[str, ...] = ("camera.mp4", "arm.mp4")


class Recorder:
    """Writes ``camera.mp4`` and ``arm.mp4`` frame by frame (nothing is kept in memory).

    Args:
        sim: A rendering backend: its latest camera frame (``last_frame``) and its
            ``overview`` view are written.
        directory: Output folder.
        fps: Frame rate of the videos [Hz] (the camera rate: real time).
    """

    def __init__(self, sim: Backend, directory: Path, fps: float) -> None:
        self.sim = sim
        size = (sim.intrinsics.width, sim.intrinsics.height)
        fourcc = cv2.VideoWriter_fourcc(*"mp4v")
        # written under temporary names, renamed when complete (legvs.records: atomic files)
        self._names = [(temporary_path(directory / n), directory / n) for n in VIDEOS]
        self.camera, self.arm = (
            cv2.VideoWriter(str(tmp), fourcc, fps, size) for tmp, _ in self._names
        )

    def add(self, k: int, obs: Observation) -> None:
        """Add the frames of iteration ``k``."""
        if self.sim.last_frame is None:
            return
        intr = self.sim.intrinsics
        frame = cv2.cvtColor(self.sim.last_frame, cv2.COLOR_RGB2BGR)
        for u, v in intr.to_pixels(obs.xy):
            cv2.circle(frame, (round(u), round(v)), 6, (0, 0, 255), 1, cv2.LINE_AA)
        if self.sim.goal_xy is not None:
            for u, v in intr.to_pixels(self.sim.goal_xy):
                cv2.drawMarker(frame, (round(u), round(v)), (0, 160, 0), cv2.MARKER_CROSS, 12)
        cv2.putText(frame, f"k={k}", (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (200, 0, 0), 1)
        self.camera.write(frame)
        self.arm.write(cv2.cvtColor(self.sim.render("overview"), cv2.COLOR_RGB2BGR))

    def close(self) -> None:
        self.camera.release()
        self.arm.release()
        for tmp, final in self._names:
            if tmp.exists():
                os.replace(tmp, final)
