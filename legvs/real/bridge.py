"""A live bridge to a ROS 2 robot over Zenoh: camera frames in, camera twists out.

ROS 2's Zenoh middleware (``rmw_zenoh_cpp``, a standard RMW from Jazzy on) carries each
message as its CDR bytes on a Zenoh key expression
``<domain>/<topic>/<package>::msg::dds_::<Type>_/<RIHS01 type hash>``. The bridge is a Zenoh
client of the robot's router (``zenohd``, ``ros2 run rmw_zenoh_cpp rmw_zenohd``) that

* subscribes to a ``sensor_msgs/msg/Image`` (or ``CompressedImage``) topic and its
  ``sensor_msgs/msg/CameraInfo`` (the calibration of the first one, unless a calibration is
  given), decoding them with ``rosbags`` (:mod:`legvs.real.rosbag`);
* steps the scenario's :class:`legvs.real.servo.Servo` on the newest frame (older frames
  waiting are dropped: the servo runs at the rate it can);
* publishes the twist as ``geometry_msgs/msg/TwistStamped`` (the frame's stamp and optical
  frame) on the twist topic, and a zero twist when the target is lost, when no frame came
  for ``frame_timeout`` seconds, when the servo stops, and when the bridge ends (Ctrl-C,
  SIGTERM, an error).

Nothing legvs-specific runs on the robot; its velocity controller subscribes to the twist
topic. The bytes are ``rosbags``' CDR serialization (the same as a bag's); each sample
carries an attachment in rmw_zenoh's layout (sequence number, source time stamp [ns],
a 16-byte publisher id). What was tested here and what needs a ROS 2 host:
``docs/real-robot.md``.
"""

from __future__ import annotations

import dataclasses
import os
import struct
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from legvs.errors import InputError, quote
from legvs.real.rosbag import DEFAULT_FRAME_ID, decode_compressed, decode_image


def _zenoh() -> Any:
    try:
        import zenoh
    except ImportError:
        raise InputError(
            "bridge: expected the eclipse-zenoh package, got it not installed (pip install "
            "'legvs[bridge]')"
        ) from None
    return zenoh


def _typestore() -> Any:
    from legvs.real.rosbag import _typestore as store

    return store()


def key_expr(store: Any, domain: int, topic: str, msgtype: str) -> str:
    """rmw_zenoh's key expression of ``topic`` (e.g. ``/camera/image_raw``) carrying
    ``msgtype`` (e.g. ``sensor_msgs/msg/Image``) in ROS domain ``domain``."""
    pkg, _, name = msgtype.split("/")
    return f"{domain}/{topic.strip('/')}/{pkg}::msg::dds_::{name}_/{store.hash_rihs01(msgtype)}"


def attachment(sequence: int, stamp_ns: int, gid: bytes) -> bytes:
    """rmw_zenoh's sample attachment: int64 sequence number, int64 source time stamp [ns],
    16-byte publisher id (little endian)."""
    return struct.pack("<qq", sequence, stamp_ns) + gid[:16].ljust(16, b"\0")


def twist_bytes(store: Any, stamp_ns: int, frame_id: str, v_c: np.ndarray) -> bytes:
    """The CDR bytes of the ``geometry_msgs/msg/TwistStamped`` of ``v_c`` [m/s, rad/s]."""
    t = store.types
    stamp = t["builtin_interfaces/msg/Time"](
        sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000)
    )
    v = [float(x) for x in np.asarray(v_c, dtype=float).reshape(6)]
    vec = t["geometry_msgs/msg/Vector3"]
    msg = t["geometry_msgs/msg/TwistStamped"](
        t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id),
        t["geometry_msgs/msg/Twist"](linear=vec(*v[:3]), angular=vec(*v[3:])),
    )
    return bytes(store.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped"))


@dataclasses.dataclass(frozen=True)
class BridgeConfig:
    """Where the bridge connects and which topics it uses.

    Attributes:
        connect: Zenoh endpoints of the robot's router, e.g. ``("tcp/192.168.1.2:7447",)``.
        listen: Endpoints to listen on instead (a peer others connect to; tests).
        domain: ``ROS_DOMAIN_ID``.
        image_topic: Image topic (``Image``; ``.../compressed``: ``CompressedImage``).
        info_topic: CameraInfo topic ("" : none, a calibration file is given).
        twist_topic: Where the twists go.
        frame_timeout: Seconds without a frame before a zero twist [s].
    """

    connect: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    listen: tuple[str, ...] = ()
    domain: int = 0
    image_topic: str = "/camera/image_raw"
    info_topic: str = "/camera/camera_info"
    twist_topic: str = "/legvs/twist"
    frame_timeout: float = 0.5

    def __post_init__(self) -> None:
        if isinstance(self.domain, bool) or not 0 <= self.domain <= 232:
            raise InputError(f"--domain: expected a ROS domain id in 0..232, got {self.domain}")
        if not self.frame_timeout > 0:
            raise InputError(f"--frame-timeout: expected > 0 s, got {self.frame_timeout}")
        for key in ("image_topic", "twist_topic"):
            topic = getattr(self, key)
            if not topic.strip("/") or " " in topic:
                raise InputError(f"--{key.replace('_', '-')}: expected a topic, got {quote(topic)}")


@dataclasses.dataclass(frozen=True)
class LiveFrame:
    """A frame received: its pixels, stamp [ns] and optical frame."""

    image: np.ndarray
    stamp_ns: int
    frame_id: str


class ZenohBridge:
    """The Zenoh session of a bridge (see the module docstring); a context manager.

    Raises:
        InputError: eclipse-zenoh not installed, or a session that cannot open.
    """

    def __init__(self, config: BridgeConfig) -> None:
        zenoh = _zenoh()
        self.config = config
        self.store = _typestore()
        conf = zenoh.Config()
        conf.insert_json5("mode", '"peer"' if config.listen else '"client"')
        conf.insert_json5("connect/endpoints", _json_list(config.connect))
        conf.insert_json5("listen/endpoints", _json_list(config.listen))
        conf.insert_json5("scouting/multicast/enabled", "false")
        try:
            self.session = zenoh.open(conf)
        except Exception as exc:  # zenoh's ZError: no router at the endpoints
            raise InputError(
                f"bridge: expected a Zenoh router at {list(config.connect)}, got {exc}"
            ) from None
        self._cv = threading.Condition()
        self._frame: LiveFrame | None = None
        self._errors: list[str] = []
        self.calibration_msg: Any = None
        compressed = config.image_topic.rstrip("/").endswith("/compressed")
        self._image_type = "sensor_msgs/msg/" + ("CompressedImage" if compressed else "Image")
        c = config
        self._subs = [
            self.session.declare_subscriber(
                key_expr(self.store, c.domain, c.image_topic, self._image_type), self._on_image
            )
        ]
        if c.info_topic:
            info = key_expr(self.store, c.domain, c.info_topic, "sensor_msgs/msg/CameraInfo")
            self._subs.append(self.session.declare_subscriber(info, self._on_info))
        twist = key_expr(self.store, c.domain, c.twist_topic, "geometry_msgs/msg/TwistStamped")
        self._pub = self.session.declare_publisher(twist)
        self._gid = os.urandom(16)
        self._seq = 0
        self.sent = 0

    # -- in ----------------------------------------------------------------------------------
    def _on_image(self, sample: Any) -> None:
        try:
            msg = self.store.deserialize_cdr(bytes(sample.payload.to_bytes()), self._image_type)
            label = f"{self.config.image_topic}"
            if self._image_type.endswith("CompressedImage"):
                img = decode_compressed(msg, label)
            else:
                img = decode_image(msg, label)
            s = msg.header.stamp
            frame = LiveFrame(img, int(s.sec) * 1_000_000_000 + int(s.nanosec), msg.header.frame_id)
        except Exception as exc:  # a frame the bridge cannot read: said once, then skipped
            with self._cv:
                self._errors.append(str(exc))
            return
        with self._cv:
            self._frame = frame
            self._cv.notify_all()

    def _on_info(self, sample: Any) -> None:
        if self.calibration_msg is None:
            payload = bytes(sample.payload.to_bytes())
            msg = self.store.deserialize_cdr(payload, "sensor_msgs/msg/CameraInfo")
            with self._cv:
                self.calibration_msg = msg
                self._cv.notify_all()

    def wait_calibration(self, timeout: float) -> Any:
        """The first CameraInfo message (None after ``timeout`` seconds)."""
        with self._cv:
            self._cv.wait_for(lambda: self.calibration_msg is not None, timeout)
            return self.calibration_msg

    def next_frame(self, timeout: float) -> LiveFrame | None:
        """The newest frame not yet taken (None after ``timeout`` seconds without one)."""
        with self._cv:
            self._cv.wait_for(lambda: self._frame is not None, timeout)
            frame, self._frame = self._frame, None
            return frame

    def errors(self) -> list[str]:
        """The reasons of the frames skipped so far (and forget them)."""
        with self._cv:
            out, self._errors = self._errors, []
            return out

    # -- out ---------------------------------------------------------------------------------
    def publish(self, v_c: np.ndarray, stamp_ns: int | None = None, frame_id: str = "") -> bytes:
        """Publish a twist (stamped ``stamp_ns``, default now); returns the CDR bytes sent."""
        stamp = time.time_ns() if stamp_ns is None else int(stamp_ns)
        data = twist_bytes(self.store, stamp, frame_id or DEFAULT_FRAME_ID, v_c)
        self._seq += 1
        self._pub.put(data, attachment=attachment(self._seq, time.time_ns(), self._gid))
        self.sent += 1
        return data

    def stop(self, frame_id: str = "") -> None:
        """Publish a zero twist (the robot stops)."""
        self.publish(np.zeros(6), None, frame_id)

    def close(self) -> None:
        """A last zero twist, then the session closed."""
        if self.session is None:
            return
        try:
            self.stop()
        finally:
            for sub in self._subs:
                sub.undeclare()
            self._pub.undeclare()
            self.session.close()
            self.session = None

    def __enter__(self) -> ZenohBridge:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _json_list(items: tuple[str, ...]) -> str:
    import json

    return json.dumps(list(items))


def serve(
    bridge: ZenohBridge, servo: Any, limit: int | None = None, until: float | None = None
) -> Iterator[tuple[int, np.ndarray, str]]:
    """Servo on the bridge's frames: ``(k, twist sent, servo status)`` for each frame.

    A zero twist is sent when the target is lost (the servo's own zero), when no frame came
    for ``frame_timeout`` seconds (``(-1, zeros, "no_frames")`` is yielded), and when the
    loop ends however it ends (:meth:`ZenohBridge.stop`). ``limit`` frames, or until
    ``until`` [monotonic s], or for ever.
    """
    k = 0
    frame_id = ""
    try:
        while (limit is None or k < limit) and (until is None or time.monotonic() < until):
            frame = bridge.next_frame(bridge.config.frame_timeout)
            if frame is None:
                bridge.stop(frame_id)
                yield -1, np.zeros(6), "no_frames"
                continue
            frame_id = frame.frame_id
            v_c = servo.step(frame.image, stamp_ns=frame.stamp_ns)
            bridge.publish(v_c, frame.stamp_ns, frame_id)
            yield k, v_c, servo.status
            k += 1
            if servo.status in ("diverged",):
                break
    finally:
        bridge.stop(frame_id)
