"""The recordings a command writes besides its run folder: a ROS 2 bag (``--bag``) and a
Rerun recording (``--rerun``), opened before the run and finished with its record."""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from legvs.scenario.spec import Scenario


class Recordings:
    """The ``--bag`` / ``--rerun`` outputs of one ``legvs run``.

    Use as a context manager: :attr:`sinks` (frame sinks for
    :func:`legvs.runs.execute.execute`) while the run lasts, then :meth:`finish` with its
    result; the files are closed however the run ends.
    """

    def __init__(self, args: argparse.Namespace, sc: Scenario, suffix: str = "") -> None:
        self.sinks: list[Callable[[Any], Any]] = []
        self._finish: list[Callable[[Any], None]] = []
        self._close: list[Callable[[], None]] = []
        dt = 1.0 / sc.camera.rate_hz
        if getattr(args, "bag", None):
            from legvs.real.rosbag import BagRecorder, FrameBagSink, record_trajectory

            bag = BagRecorder(_with_suffix(args.bag, suffix, ""), storage=args.bag_storage)
            self._close.append(bag.close)
            self.sinks.append(lambda backend: FrameBagSink(bag, backend, dt))
            self._finish.append(lambda res: record_trajectory(bag, res.trajectory))
        if getattr(args, "rerun", None):
            from legvs.output.rerun import RerunFrameSink, RerunLog

            log = RerunLog(_with_suffix(args.rerun, suffix, ".rrd"), f"legvs {sc.name}")
            self._close.append(log.close)
            self.sinks.append(lambda backend: RerunFrameSink(log, backend, dt))
            self._finish.append(lambda res: log.trajectory(res.trajectory))

    def __enter__(self) -> Recordings:
        return self

    def __exit__(self, *exc: object) -> None:
        for close in reversed(self._close):
            close()

    def finish(self, res: Any) -> Any:
        """Write the run's record ``res`` (a :class:`legvs.runs.execute.RunResult`)."""
        for finish in self._finish:
            finish(res)
        return res


class ServoRecordings:
    """The ``--bag`` / ``--rerun`` outputs of a :class:`legvs.Servo` (``legvs replay``,
    ``legvs bridge``): attached to the servo as its sinks, closed once by :meth:`close`.

    The bag opens first, with ``frame_id`` (empty: the default), or, with ``frame_id``
    None, when :meth:`open_bag` is first called (a replay names it from its first frame);
    the Rerun recording opens at once."""

    def __init__(
        self, args: argparse.Namespace, servo: Any, name: str, frame_id: str | None = ""
    ) -> None:
        self._args, self._servo = args, servo
        self.bag: Any = None
        self.rerun: Any = None
        if frame_id is not None:
            self.open_bag(frame_id)
        if getattr(args, "rerun", None):
            from legvs.output.rerun import RerunLog, RerunServoSink

            self.rerun = RerunServoSink(RerunLog(args.rerun, name))
            servo.attach(self.rerun)

    def open_bag(self, frame_id: str = "") -> None:
        """Open and attach the ``--bag`` recorder, once (``frame_id`` empty: the default)."""
        if self._args.bag and self.bag is None:
            from legvs.real.rosbag import BagRecorder

            self.bag = BagRecorder(self._args.bag, frame_id, self._args.bag_storage)
            self._servo.attach(self.bag)

    def close(self) -> None:
        """Finish the bag and the recording (each once)."""
        for sink in (self.bag, self.rerun):
            if sink is not None:
                sink.close()
        self.bag = self.rerun = None


def _with_suffix(path: str, suffix: str, ext: str) -> Path:
    """``path`` with ``-<suffix>`` before its extension ``ext`` (one file per feature set of
    ``legvs compare``); ``path`` itself without a suffix."""
    if not suffix:
        return Path(path)
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", suffix)
    p = Path(path)
    if ext and p.suffix == ext:
        return p.with_name(f"{p.stem}-{safe}{ext}")
    return p.with_name(f"{p.name}-{safe}")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``--bag`` and ``--bag-storage`` (and ``--rerun``) of ``legvs run`` and ``legvs replay``."""
    p.add_argument(
        "--bag",
        metavar="DIR",
        help="also write a ROS 2 bag (a new folder): the camera twists (TwistStamped, "
        "optical frame), s and s - s*, the status, and a rendering backend's frames with "
        "their CameraInfo (docs/real-robot.md)",
    )
    p.add_argument(
        "--bag-storage", choices=["mcap", "sqlite3"], default="mcap", help="the bag's format"
    )
    p.add_argument(
        "--rerun",
        metavar="FILE.rrd",
        help="also write a Rerun recording: frames with the detections and the goal, "
        "s - s*, the twist, the camera's and the arm's poses (pip install 'legvs[rerun]')",
    )


def add_bag_arguments(p: Any) -> None:
    """The input bag options of ``legvs detect`` and ``legvs replay``
    (:func:`legvs.real.rosbag.input_calibration`)."""
    p.add_argument(
        "--image-topic",
        metavar="TOPIC",
        help="a bag's Image or CompressedImage topic (default: its only one)",
    )
    p.add_argument(
        "--info-topic",
        metavar="TOPIC",
        help="a bag's CameraInfo topic (default: the one beside the image topic); used "
        "unless --calibration is given",
    )
    p.add_argument(
        "--stream",
        choices=["raw", "rectified"],
        help="the frames are the raw images (K and distortion) or rectified ones (P, no "
        "distortion) (default: rectified for an image_rect* topic, else raw)",
    )
