"""ROS 2 bags in and out, with the pure-Python ``rosbags`` (no ROS installation).

In: :func:`bag_frames` reads the frames of one ``sensor_msgs/msg/Image`` or
``sensor_msgs/msg/CompressedImage`` topic of a rosbag2 (a bag folder with its
``metadata.yaml``, or one ``.mcap`` or ``.db3`` file), in the bag's order, each as the RGB
(or grey) ``uint8`` array a PNG of the same pixels gives (:func:`legvs.real.frames.read_image`),
so a frame measures the same from a bag and from an image file, bit for bit.
:func:`bag_calibration` reads the first ``sensor_msgs/msg/CameraInfo`` of the camera's
``camera_info`` topic (:func:`legvs.camera.calibration.from_camera_info`).

Image encodings read (``sensor_msgs/image_encodings``): ``rgb8``, ``bgr8``, ``rgba8``,
``bgra8``, ``mono8``, ``8UC1``, ``8UC3`` (BGR, as OpenCV), ``mono16`` and ``16UC1`` (either
byte order; scaled to 8 bits when measured), ``yuv422``/``uyvy``, ``yuv422_yuy2``/``yuyv``
and the 8-bit Bayer patterns (``bayer_rggb8``, ``bayer_bggr8``, ``bayer_gbrg8``,
``bayer_grbg8``, demosaiced by OpenCV); compressed images in any format OpenCV decodes
(``jpeg``, ``png``, ``"bgr8; jpeg compressed bgr8"``). Sizes are checked before any pixel
is decoded (:data:`legvs.core.files.MAX_IMAGE_PIXELS`).

Out: :class:`BagRecorder` writes, per servo step, the camera twist as
``geometry_msgs/msg/TwistStamped`` (in the camera's optical frame, x right, y down, z
forward, stamped with the frame's stamp), the features ``s`` and ``s - s*`` as
``std_msgs/msg/Float64MultiArray`` (the feature names, comma-separated, as the label of
its one dimension) and the servo's status as ``diagnostic_msgs/msg/DiagnosticArray``
(level OK, WARN for a lost target, ERROR for a divergence; the status and ``|s - s*|``
as key/values), to an MCAP (default) or sqlite3 rosbag2 that ROS 2, Foxglove and
``mcap-ros2-support`` read. :func:`record_trajectory` writes a finished run's record.

Topics written: :data:`TWIST_TOPIC`, :data:`FEATURES_TOPIC`, :data:`ERROR_TOPIC`,
:data:`STATUS_TOPIC`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from legvs.camera.calibration import Calibration, camera_info, from_camera_info
from legvs.core.files import MAX_IMAGE_PIXELS, check_image_size, quiet_stderr
from legvs.errors import InputError, quote

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
INFO_TYPE = "sensor_msgs/msg/CameraInfo"
TWIST_TOPIC = "/legvs/twist"
FEATURES_TOPIC = "/legvs/features"
ERROR_TOPIC = "/legvs/error"
STATUS_TOPIC = "/legvs/status"
#: The camera topics a run writes its rendered frames to.
IMAGE_TOPIC = "/camera/image_raw"
INFO_TOPIC = "/camera/camera_info"
#: The optical frame a twist is stamped in when the frames name none.
DEFAULT_FRAME_ID = "camera_optical_frame"
#: ``diagnostic_msgs/msg/DiagnosticStatus`` level of each servo status.
STATUS_LEVELS = {"target_lost": 1, "diverged": 2, "failed": 2}

#: ``encoding -> (channels, dtype, OpenCV conversion to RGB or None)`` of raw images.
_ENCODINGS: dict[str, tuple[int, str, str | None]] = {
    "rgb8": (3, "u1", None),
    "bgr8": (3, "u1", "COLOR_BGR2RGB"),
    "8UC3": (3, "u1", "COLOR_BGR2RGB"),
    "rgba8": (4, "u1", "COLOR_RGBA2RGB"),
    "bgra8": (4, "u1", "COLOR_BGRA2RGB"),
    "mono8": (1, "u1", None),
    "8UC1": (1, "u1", None),
    "mono16": (1, "u2", None),
    "16UC1": (1, "u2", None),
    "yuv422": (2, "u1", "COLOR_YUV2RGB_UYVY"),
    "uyvy": (2, "u1", "COLOR_YUV2RGB_UYVY"),
    "yuv422_yuy2": (2, "u1", "COLOR_YUV2RGB_YUY2"),
    "yuyv": (2, "u1", "COLOR_YUV2RGB_YUY2"),
    # OpenCV names a Bayer pattern by its second row's first two pixels
    "bayer_rggb8": (1, "u1", "COLOR_BayerBG2RGB"),
    "bayer_bggr8": (1, "u1", "COLOR_BayerRG2RGB"),
    "bayer_gbrg8": (1, "u1", "COLOR_BayerGR2RGB"),
    "bayer_grbg8": (1, "u1", "COLOR_BayerGB2RGB"),
}
#: Raw image encodings read.
ENCODINGS = tuple(_ENCODINGS)


@dataclasses.dataclass(frozen=True)
class BagFrame:
    """One camera frame of a bag.

    Attributes:
        label: ``<bag>:<topic>#<index>`` (named in messages).
        image: ``(H, W, 3)`` RGB or ``(H, W)`` grey (``uint8``; ``uint16`` for 16-bit).
        stamp_ns: The message header's stamp [ns] (the capture time).
        log_time_ns: When the bag recorded it [ns].
        frame_id: The header's frame (the camera's optical frame).
    """

    label: str
    image: np.ndarray
    stamp_ns: int
    log_time_ns: int
    frame_id: str


def is_bag(path: str | Path) -> bool:
    """True for a rosbag2: a folder with ``metadata.yaml``, or a ``.mcap`` / ``.db3`` file."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.suffix.lower() in (".mcap", ".db3") and p.is_file()


def _typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _reader(path: str | Path) -> Any:
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise InputError(
            f"{path}: expected the rosbags package to read a bag, got it not installed "
            "(pip install 'legvs[ros]')"
        ) from None
    return AnyReader([Path(path)], default_typestore=_typestore())


def _open(path: str | Path) -> Any:
    """The opened reader of a bag (an InputError for what cannot be read)."""
    if not is_bag(path):
        raise InputError(
            f"{path}: expected a rosbag2 (a folder with metadata.yaml, or a .mcap or .db3 "
            "file), got none"
        )
    reader = _reader(path)
    try:
        reader.open()
    except Exception as exc:  # rosbags' errors: a corrupt or foreign file
        raise InputError(
            f"{path}: expected a readable rosbag2, got {quote(str(exc) or type(exc).__name__)}"
        ) from None
    return reader


def _topics(reader: Any, types: Sequence[str]) -> list[str]:
    return sorted({c.topic for c in reader.connections if c.msgtype in types})


def image_topic(reader: Any, path: str | Path, topic: str | None) -> str:
    """The camera topic: ``topic`` (checked), else the bag's only image topic."""
    topics = _topics(reader, IMAGE_TYPES)
    if topic is not None:
        if topic not in topics:
            raise InputError(
                f"{path}: --image-topic: expected one of the bag's image topics {topics}, got "
                f"{quote(topic)}"
            )
        return topic
    if len(topics) != 1:
        what = "none" if not topics else f"{len(topics)}: {topics} (choose with --image-topic)"
        raise InputError(f"{path}: expected one Image or CompressedImage topic, got {what}")
    return topics[0]


def info_topic(reader: Any, path: str | Path, image: str, topic: str | None) -> str | None:
    """The ``CameraInfo`` topic of the camera ``image``: ``topic`` (checked), else the only one,
    else the one beside the image topic (``/cam/image_raw[/compressed]`` ->
    ``/cam/camera_info``); None when the bag has none."""
    topics = _topics(reader, (INFO_TYPE,))
    if topic is not None:
        if topic not in topics:
            raise InputError(
                f"{path}: --info-topic: expected one of the bag's CameraInfo topics {topics}, "
                f"got {quote(topic)}"
            )
        return topic
    if len(topics) <= 1:
        return topics[0] if topics else None
    parts = image.rstrip("/").split("/")
    for cut in (1, 2):  # beside image_raw, beside image_raw/compressed
        guess = "/".join(parts[:-cut]) + "/camera_info"
        if guess in topics:
            return guess
    raise InputError(
        f"{path}: expected one CameraInfo topic for {image}, got {len(topics)}: {topics} "
        "(choose with --info-topic)"
    )


def stream_of(topic: str) -> str:
    """``"rectified"`` for an ``image_rect*`` topic (image_proc's names), else ``"raw"``."""
    parts = [p for p in topic.split("/") if p and p != "compressed"]
    return "rectified" if parts and parts[-1].startswith("image_rect") else "raw"


def bag_calibration(
    path: str | Path,
    image: str | None = None,
    topic: str | None = None,
    stream: str | None = None,
) -> Calibration | None:
    """The calibration in a bag: its camera's first ``CameraInfo`` (None when it has none).

    Args:
        path: The bag.
        image: The image topic (default: the bag's only one).
        topic: The ``CameraInfo`` topic (default: see :func:`info_topic`).
        stream: ``"raw"`` or ``"rectified"`` (default: from the image topic's name,
            :func:`stream_of`).

    Raises:
        InputError: no such bag or topic, or a CameraInfo refused by
            :func:`legvs.camera.calibration.from_camera_info` (naming the bag and topic).
    """
    reader = _open(path)
    try:
        image = image_topic(reader, path, image)
        info = info_topic(reader, path, image, topic)
        if info is None:
            return None
        cons = [c for c in reader.connections if c.topic == info]
        for con, _, raw in reader.messages(connections=cons):
            msg = reader.deserialize(raw, con.msgtype)
            return from_camera_info(msg, f"{path}:{info}", stream or stream_of(image))
        return None
    finally:
        reader.close()


def bag_frames(
    path: str | Path, topic: str | None = None, limit: int | None = None
) -> Iterator[BagFrame]:
    """The frames of a bag's camera topic, in the bag's order (see the module docstring).

    Args:
        path: The bag.
        topic: The image topic (default: the bag's only one).
        limit: At most this many frames.

    Raises:
        InputError: no such bag or topic, a topic without frames, an encoding not read, a
            frame too large or whose data does not hold its size.
    """
    reader = _open(path)
    try:
        topic = image_topic(reader, path, topic)
        cons = [c for c in reader.connections if c.topic == topic]
        k = 0
        for con, log_ns, raw in reader.messages(connections=cons):
            if limit is not None and k >= limit:
                return
            msg = reader.deserialize(raw, con.msgtype)
            label = f"{path}:{topic}#{k}"
            if con.msgtype.endswith("CompressedImage"):
                img = decode_compressed(msg, label)
            else:
                img = decode_image(msg, label)
            stamp = msg.header.stamp
            yield BagFrame(
                label,
                img,
                int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec),
                int(log_ns),
                str(msg.header.frame_id),
            )
            k += 1
        if k == 0:
            raise InputError(f"{path}: {topic}: expected frames, got none")
    finally:
        reader.close()


def decode_image(msg: Any, label: str = "image") -> np.ndarray:
    """The pixels of a ``sensor_msgs/msg/Image`` (see the module docstring), not copied when
    they are already RGB or grey.

    Raises:
        InputError: an encoding not read, a size too large, or data shorter than
            ``height x step``.
    """
    enc, h, w, step = str(msg.encoding), int(msg.height), int(msg.width), int(msg.step)
    if enc not in _ENCODINGS:
        raise InputError(f"{label}: encoding: expected one of {list(ENCODINGS)}, got {quote(enc)}")
    if not (0 < w and 0 < h and w * h <= MAX_IMAGE_PIXELS):
        raise InputError(
            f"{label}: width/height: expected at most {MAX_IMAGE_PIXELS} pixels, got {w}x{h}"
        )
    channels, kind, conversion = _ENCODINGS[enc]
    dtype = np.dtype(kind).newbyteorder(">" if msg.is_bigendian else "<")
    row = w * channels * dtype.itemsize
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
    if step < row or data.size < step * h:
        raise InputError(
            f"{label}: data: expected {h} rows of step >= {row} bytes, got step {step} and "
            f"{data.size} bytes"
        )
    rows = data[: step * h].reshape(h, step)[:, :row]
    if dtype.itemsize > 1:  # 16-bit grey, in native byte order
        return np.ascontiguousarray(rows).view(dtype).reshape(h, w).astype(np.uint16)
    img = rows.reshape(h, w, channels) if channels > 1 else rows
    if conversion is None:
        return img
    import cv2

    return cv2.cvtColor(np.ascontiguousarray(img), getattr(cv2, conversion))


def decode_compressed(msg: Any, label: str = "image") -> np.ndarray:
    """The RGB pixels of a ``sensor_msgs/msg/CompressedImage`` (as
    :func:`legvs.real.frames.read_image` decodes the same file).

    Raises:
        InputError: a depth image (``compressedDepth``), a size too large, or data OpenCV
            cannot decode.
    """
    import cv2

    fmt = str(msg.format)
    if "compressedDepth" in fmt:
        raise InputError(f"{label}: format: expected a colour or grey image, got {quote(fmt)}")
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1).tobytes()
    check_image_size(data, label)
    with quiet_stderr():
        try:
            bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        except cv2.error:
            bgr = None
    if bgr is None or bgr.size == 0:
        raise InputError(f"{label}: data: expected a {fmt} image, got data that cannot be decoded")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


# -- out --------------------------------------------------------------------------------------
def _stamp(types: dict[str, Any], stamp_ns: int) -> Any:
    return types["builtin_interfaces/msg/Time"](
        sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000)
    )


class BagRecorder:
    """A rosbag2 of a servo's steps (see the module docstring), written as they come.

    Use as a context manager, or call :meth:`close`; ``servo.attach(recorder)`` writes every
    :meth:`legvs.real.servo.Servo.step`.

    Args:
        path: The bag to create: a folder (``metadata.yaml`` and one ``.mcap`` or ``.db3``
            file in it); it must not exist.
        frame_id: The camera's optical frame, for the twists' headers.
        storage: ``"mcap"`` or ``"sqlite3"``.

    Raises:
        InputError: an existing path, an unknown storage, or rosbags not installed.
    """

    def __init__(
        self, path: str | Path, frame_id: str = DEFAULT_FRAME_ID, storage: str = "mcap"
    ) -> None:
        try:
            from rosbags.rosbag2 import StoragePlugin, Writer
        except ImportError:
            raise InputError(
                f"{path}: expected the rosbags package to write a bag, got it not installed "
                "(pip install 'legvs[ros]')"
            ) from None
        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise InputError(
                f"--bag-storage: expected one of {list(plugins)}, got {quote(storage)}"
            )
        self.path = Path(path)
        if self.path.exists():
            raise InputError(f"{path}: expected a new bag folder, got an existing path")
        self.frame_id = frame_id or DEFAULT_FRAME_ID
        self.store = _typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=plugins[storage])
        try:
            self._writer.open()
        except Exception as exc:  # a folder that cannot be created
            raise InputError(f"{path}: expected a writable bag folder, got {exc}") from None
        types = {
            TWIST_TOPIC: "geometry_msgs/msg/TwistStamped",
            FEATURES_TOPIC: "std_msgs/msg/Float64MultiArray",
            ERROR_TOPIC: "std_msgs/msg/Float64MultiArray",
            STATUS_TOPIC: "diagnostic_msgs/msg/DiagnosticArray",
        }
        self._cons = {
            topic: self._writer.add_connection(topic, msgtype, typestore=self.store)
            for topic, msgtype in types.items()
        }
        self.count = 0

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Finish the bag (its index and ``metadata.yaml``)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def _put(self, topic: str, stamp_ns: int, msg: Any) -> None:
        con = self._cons[topic]
        self._writer.write(con, stamp_ns, self.store.serialize_cdr(msg, con.msgtype))

    def write(
        self,
        stamp_ns: int,
        v_c: np.ndarray,
        status: str,
        message: str = "",
        names: Sequence[str] = (),
        s: np.ndarray | None = None,
        error: np.ndarray | None = None,
    ) -> None:
        """One step: the twist, the features (when measured) and the status at ``stamp_ns``.

        Args:
            stamp_ns: The frame's stamp [ns] (the headers' stamp and the bag's log time).
            v_c: ``(6,)`` camera twist ``(v, w)`` in the optical frame [m/s, rad/s].
            status: The servo's status; message: why.
            names: The feature names; s, error: ``(k,)`` ``s`` and ``s - s*`` (None: the
                target was not measured, nothing written for them).
        """
        t = self.store.types
        stamp_ns = int(stamp_ns)
        header = t["std_msgs/msg/Header"](stamp=_stamp(t, stamp_ns), frame_id=self.frame_id)
        v = [float(x) for x in np.asarray(v_c, dtype=float).reshape(6)]
        vec = t["geometry_msgs/msg/Vector3"]
        twist = t["geometry_msgs/msg/Twist"](linear=vec(*v[:3]), angular=vec(*v[3:]))
        self._put(TWIST_TOPIC, stamp_ns, t["geometry_msgs/msg/TwistStamped"](header, twist))
        label = ",".join(names)
        for topic, values in ((FEATURES_TOPIC, s), (ERROR_TOPIC, error)):
            if values is None:
                continue
            a = np.asarray(values, dtype=float).reshape(-1)
            dim = t["std_msgs/msg/MultiArrayDimension"](label=label, size=a.size, stride=a.size)
            layout = t["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0)
            self._put(topic, stamp_ns, t["std_msgs/msg/Float64MultiArray"](layout, a))
        kv = t["diagnostic_msgs/msg/KeyValue"]
        values = [kv(key="status", value=status)]
        if error is not None:
            norm = float(np.linalg.norm(np.asarray(error, dtype=float)))
            values.append(kv(key="error_norm", value=repr(norm)))
        diag = t["diagnostic_msgs/msg/DiagnosticStatus"](
            level=STATUS_LEVELS.get(status, 0),
            name="legvs",
            message=f"{status}: {message}" if message else status,
            hardware_id=self.frame_id,
            values=values,
        )
        self._put(STATUS_TOPIC, stamp_ns, t["diagnostic_msgs/msg/DiagnosticArray"](header, [diag]))
        self.count += 1

    def write_frame(self, stamp_ns: int, image: np.ndarray, calibration: Calibration) -> None:
        """A camera frame (``rgb8`` or ``mono8``) on :data:`IMAGE_TOPIC` and its calibration
        on :data:`INFO_TOPIC`, stamped ``stamp_ns``."""
        t = self.store.types
        for topic, msgtype in ((IMAGE_TOPIC, "Image"), (INFO_TOPIC, "CameraInfo")):
            if topic not in self._cons:
                name = f"sensor_msgs/msg/{msgtype}"
                self._cons[topic] = self._writer.add_connection(topic, name, typestore=self.store)
        img = np.ascontiguousarray(image, dtype=np.uint8)
        h, w = img.shape[:2]
        channels = 1 if img.ndim == 2 else img.shape[2]
        header = t["std_msgs/msg/Header"](stamp=_stamp(t, stamp_ns), frame_id=self.frame_id)
        msg = t["sensor_msgs/msg/Image"](
            header, h, w, "mono8" if channels == 1 else "rgb8", 0, w * channels, img.reshape(-1)
        )
        self._put(IMAGE_TOPIC, stamp_ns, msg)
        self._put(INFO_TOPIC, stamp_ns, camera_info_message(t, calibration, header))

    def on_step(
        self,
        servo: Any,
        v_c: np.ndarray,
        stamp_ns: int,
        measured: bool,
        frame: Any = None,
        T_wc: np.ndarray | None = None,
    ) -> None:
        """A :meth:`legvs.real.servo.Servo.step` (the servo's hook): its twist, its status,
        and its features when this frame was measured."""
        names = servo.goal.features.names()
        s = servo.last.s if measured else None
        self.write(
            stamp_ns, v_c, servo.status, servo.message, names, s, servo.error if measured else None
        )


def camera_info_message(types: dict[str, Any], cal: Calibration, header: Any) -> Any:
    """The ``sensor_msgs/msg/CameraInfo`` of ``cal`` (:func:`legvs.camera.calibration.camera_info`)
    in ``types`` (a rosbags typestore's) with ``header``."""
    info = camera_info(cal)
    roi = types["sensor_msgs/msg/RegionOfInterest"](**info.pop("roi"))  # type: ignore[arg-type]
    arrays = {k: np.asarray(info.pop(k), dtype=float) for k in ("d", "k", "r", "p")}
    return types["sensor_msgs/msg/CameraInfo"](header=header, roi=roi, **info, **arrays)


class FrameBagSink:
    """Writes a rendering backend's frames to a bag as a camera would publish them
    (:meth:`BagRecorder.write_frame`, the frame of iteration ``k`` stamped ``k dt``): a run's
    bag then holds what a replay reads. A :class:`legvs.runs.execute.FrameSink`."""

    def __init__(self, recorder: BagRecorder, backend: Any, dt: float) -> None:
        self.recorder, self.backend, self.dt = recorder, backend, dt
        self.calibration = Calibration.from_intrinsics(backend.intrinsics)

    def add(self, k: int, obs: Any) -> None:
        """Write iteration ``k``'s frame (none for a backend that does not render)."""
        frame = getattr(self.backend, "last_frame", None)
        if frame is not None:
            self.recorder.write_frame(round(k * self.dt * 1e9), frame, self.calibration)

    def close(self) -> None:
        """Nothing: the recorder is closed by its owner."""


def record_trajectory(
    recorder: BagRecorder, traj: Any, t0_ns: int = 0, status_each: str = "running"
) -> None:
    """Write a finished run's record (:class:`legvs.loop.trajectory.Trajectory`): one step per
    iteration, stamped ``t0_ns + t`` (the frames' simulated times), the last with the run's
    status."""
    n = len(traj.t)
    for i in range(n):
        last = i == n - 1
        recorder.write(
            t0_ns + round(float(traj.t[i]) * 1e9),
            traj.v_c[i],
            traj.status if last else status_each,
            traj.message if last else "",
            traj.names,
            traj.s[i],
            traj.error[i],
        )


# -- the command line's inputs ----------------------------------------------------------------
def input_calibration(
    inputs: Sequence[str],
    calibration: str | None,
    image: str | None = None,
    info: str | None = None,
    stream: str | None = None,
) -> Calibration | str | None:
    """The calibration of a command's frames: the file ``calibration`` (read for ``stream``),
    else the first bag's ``CameraInfo`` among ``inputs``, else None (the scenario's camera).

    ``stream`` defaults to the bag's image topic's (:func:`stream_of`), else ``"raw"``.

    Raises:
        InputError: as :func:`bag_calibration` and
            :func:`legvs.camera.calibration.load_calibration`.
    """
    from legvs.camera.calibration import load_calibration

    bags = [name for name in inputs if is_bag(name)]
    if stream is None and bags:
        reader = _open(bags[0])
        try:
            stream = stream_of(image_topic(reader, bags[0], image))
        finally:
            reader.close()
    if calibration is not None:
        return load_calibration(calibration, stream or "raw")
    for bag in bags:
        cal = bag_calibration(bag, image, info, stream)
        if cal is not None:
            return cal
    if stream == "rectified":
        raise InputError(
            "--stream rectified: expected a calibration with P (--calibration FILE or a "
            "bag's CameraInfo), got none"
        )
    return None
