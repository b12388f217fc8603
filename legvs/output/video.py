"""MP4 videos of a run: the camera view (detected target and goal drawn over it) and the arm.

The files are H.264 (``libx264``, ``yuv420p``, ``+faststart``), which browsers, GitHub and
Jupyter play. They are encoded by the ffmpeg executable that the ``imageio-ffmpeg`` wheel
carries (``opencv-python-headless`` cannot write H.264 and there may be no ``ffmpeg`` on
``PATH``); frames are piped to it one by one, nothing is kept in memory.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from legvs.errors import LegvsError
from legvs.records.files import create_temporary
from legvs.sim.base import Backend
from legvs.sim.observation import Observation
from legvs.vision.segment import area_resize

#: x264 settings: constant quality 18 (visually lossless), fast preset.
X264_PARAMS = ("-crf", "18", "-preset", "veryfast", "-movflags", "+faststart")


class H264Writer:
    """An H.264 MP4 file written frame by frame from ``(H, W, 3)`` uint8 RGB images.

    Odd widths or heights (``yuv420p`` needs even sizes) are padded by one white pixel
    on the right or bottom. ffmpeg writes a temporary ``.<stem>.tmp<...>.mp4`` beside
    ``path`` (created exclusively, never through a link:
    :func:`legvs.records.files.create_temporary`), renamed to ``path`` once :meth:`close`
    has finished it: a killed run leaves no torn ``path``.

    Args:
        path: Output ``.mp4`` file.
        size: ``(width, height)`` of the frames [pixel].
        fps: Frame rate [Hz].
    """

    def __init__(self, path: Path, size: tuple[int, int], fps: float) -> None:
        try:
            import imageio_ffmpeg
        except ImportError:
            raise LegvsError(
                "video: expected the imageio-ffmpeg package (pip install imageio-ffmpeg), got "
                "none installed"
            ) from None
        self.size = (int(size[0]), int(size[1]))
        self.padded = (self.size[0] + self.size[0] % 2, self.size[1] + self.size[1] % 2)
        self.path = Path(path)
        # created here, exclusively and without following a link, under an unguessable
        # name: ffmpeg then writes into this regular file, never through a planted link
        self._part, fd = create_temporary(self.path)
        os.close(fd)
        try:
            self._gen = imageio_ffmpeg.write_frames(
                str(self._part),
                self.padded,
                fps=float(fps),
                codec="libx264",
                quality=None,
                pix_fmt_out="yuv420p",
                macro_block_size=1,
                ffmpeg_log_level="error",
                output_params=list(X264_PARAMS),
            )
            self._gen.send(None)  # start ffmpeg
        except BaseException:
            self._part.unlink(missing_ok=True)
            raise

    def write(self, rgb: np.ndarray) -> None:
        """Append one frame."""
        frame = np.asarray(rgb, dtype=np.uint8)
        if self.padded != self.size:
            out = np.full((self.padded[1], self.padded[0], 3), 255, np.uint8)
            out[: frame.shape[0], : frame.shape[1]] = frame
            frame = out
        self._gen.send(np.ascontiguousarray(frame))

    def close(self) -> None:
        """Finish the file (ffmpeg writes the index), then give it its name."""
        self._gen.close()
        if self._part.exists():
            os.replace(self._part, self.path)


class Recorder:
    """Writes ``camera.mp4`` and ``arm.mp4`` (H.264) frame by frame, and ``camera_raw.mp4``:
    the hand camera's frames as rendered, nothing drawn over them (input for
    ``legvs detect`` and ``scripts/replay_video.py``).

    Args:
        sim: A rendering backend: its latest camera frame (``last_frame``) and its
            ``overview`` view are written.
        directory: Output folder.
        fps: Frame rate of the videos [Hz] (the camera rate: real time).
    """

    def __init__(self, sim: Backend, directory: Path, fps: float) -> None:
        self.sim = sim
        size = (sim.intrinsics.width, sim.intrinsics.height)
        self.camera = H264Writer(directory / "camera.mp4", size, fps)
        self.arm = H264Writer(directory / "arm.mp4", size, fps)
        self.raw = H264Writer(directory / "camera_raw.mp4", size, fps)

    def add(self, k: int, obs: Observation) -> None:
        """Add the frames of iteration ``k``."""
        raw = self.sim.last_frame  # read once: a supersampling backend resizes on demand
        if raw is None:
            return
        intr = self.sim.intrinsics
        self.raw.write(raw)
        frame = raw.copy()  # RGB: colours below are (r, g, b)
        for u, v in intr.to_pixels(obs.xy):
            cv2.circle(frame, (round(u), round(v)), 6, (255, 0, 0), 1, cv2.LINE_AA)
        if self.sim.goal_xy is not None:
            for u, v in intr.to_pixels(self.sim.goal_xy):
                cv2.drawMarker(frame, (round(u), round(v)), (0, 160, 0), cv2.MARKER_CROSS, 12)
        cv2.putText(frame, f"k={k}", (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 200), 1)
        self.camera.write(frame)
        self.arm.write(area_resize(self.sim.render("overview"), intr))

    def close(self) -> None:
        self.camera.close()
        self.arm.close()
        self.raw.close()
