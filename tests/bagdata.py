"""Camera frames of the four-dot target and rosbag2 files of them, written with ``rosbags``.

The frames are drawn with OpenCV (dots projected through a camera matrix and lens
distortion, drawn at 8x and area-averaged); the bags hold them as a camera driver publishes
them: ``sensor_msgs/msg/Image`` in an encoding, or ``CompressedImage``, with a
``CameraInfo`` on ``/cam/camera_info``.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import yaml

from legvs.camera.calibration import Calibration

W, H = 320, 240
K = np.array([[260.0, 0.0, 161.3], [0.0, 261.0, 118.6], [0.0, 0.0, 1.0]])
DISTORTION = np.array([-0.2, 0.05, 0.0005, -0.001, 0.0])
CALIBRATION = Calibration(K, DISTORTION, W, H, model="plumb_bob", name="cam")
#: Camera poses (rvec, tvec) of the frames: the servo's record moves toward the goal.
POSES = [
    ((0.12, -0.15, 0.3), (-0.11, 0.18, 0.9)),
    ((0.08, -0.1, 0.2), (-0.1, 0.17, 0.85)),
    ((0.04, -0.05, 0.1), (-0.09, 0.16, 0.82)),
]
STAMP0_NS = 1_766_500_000_123_456_789  # a capture time in 2025, to the nanosecond
PERIOD_NS = 33_333_333


def draw(rvec, tvec, ss: int = 8) -> np.ndarray:
    """An RGB frame of the quadrilateral's four dots seen from ``(rvec, tvec)``."""
    from legvs.targets import QUADRILATERAL

    pts = np.c_[np.array(QUADRILATERAL), np.zeros(len(QUADRILATERAL))]
    uv = cv2.projectPoints(pts, np.array(rvec), np.array(tvec), K, DISTORTION)[0].reshape(-1, 2)
    big = np.full((H * ss, W * ss), 255, np.uint8)
    for u, v in uv:
        c = (round((ss * u + (ss - 1) / 2) * 16), round((ss * v + (ss - 1) / 2) * 16))
        cv2.circle(big, c, round(ss * 5.0 * 16), 0, -1, cv2.LINE_8, 4)
    grey = cv2.resize(big, (W, H), interpolation=cv2.INTER_AREA)
    rgb = np.repeat(grey[..., None], 3, axis=2)
    rgb[..., 0] = np.minimum(255, rgb[..., 0].astype(int) + 3)  # not quite grey: colour matters
    return rgb


def frames() -> list[np.ndarray]:
    return [draw(r, t) for r, t in POSES]


def scenario(tmp_path: Path) -> Path:
    data = {
        "backend": "kinematic",
        "target": {"shape": "quadrilateral", "kind": "points"},
        "desired": {"depth": 0.8},
        "camera": {"resolution": [W, H]},
        "vision": {"centroid": "weighted"},
    }
    path = tmp_path / "sc.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _image_msg(types, header, rgb: np.ndarray, encoding: str):
    if encoding in ("png", "jpeg"):
        ok, data = cv2.imencode(f".{'jpg' if encoding == 'jpeg' else 'png'}", rgb[..., ::-1])
        assert ok
        return types["sensor_msgs/msg/CompressedImage"](header, encoding, data.reshape(-1))
    pixels = {
        "rgb8": rgb,
        "bgr8": rgb[..., ::-1],
        "rgba8": np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)]),
        "mono8": rgb[..., 1],
    }[encoding]
    pixels = np.ascontiguousarray(pixels)
    step = pixels.shape[1] * (1 if pixels.ndim == 2 else pixels.shape[2])
    return types["sensor_msgs/msg/Image"](header, H, W, encoding, 0, step, pixels.reshape(-1))


def write_bag(
    path: Path,
    images: list[np.ndarray],
    encoding: str = "rgb8",
    storage: str = "mcap",
    calibration: Calibration | None = CALIBRATION,
    topic: str = "/cam/image_raw",
) -> Path:
    """A rosbag2 folder of ``images`` on ``topic`` (and ``calibration`` on
    ``/cam/camera_info``, once before the frames)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from legvs.real.rosbag import camera_info_message

    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    msgtype = "sensor_msgs/msg/" + ("CompressedImage" if encoding in ("png", "jpeg") else "Image")
    with Writer(path, version=9, storage_plugin=plugin) as w:
        if calibration is not None:
            info = w.add_connection(
                "/cam/camera_info", "sensor_msgs/msg/CameraInfo", typestore=store
            )
        img = w.add_connection(topic, msgtype, typestore=store)
        for k, rgb in enumerate(images):
            stamp = STAMP0_NS + k * PERIOD_NS
            time = t["builtin_interfaces/msg/Time"](
                sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000
            )
            header = t["std_msgs/msg/Header"](stamp=time, frame_id="cam_optical_frame")
            if calibration is not None and k == 0:
                msg = camera_info_message(t, calibration, header)
                w.write(info, stamp, store.serialize_cdr(msg, info.msgtype))
            msg = _image_msg(t, header, rgb, encoding)
            w.write(img, stamp + 2_000_000, store.serialize_cdr(msg, msgtype))
    return path
