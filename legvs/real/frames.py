"""Frames from files and cameras: still images, video files and a live camera, in order.

Decoding is bounded: an image's header is read before its pixels, and an image larger
than :data:`legvs.core.files.MAX_IMAGE_PIXELS` is refused before it is decoded; a video's or
a camera's frame size is checked on its first frame. OpenCV's and FFmpeg's own
messages on the terminal are silenced (the error raised says what went wrong).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from legvs.core.files import MAX_IMAGE_PIXELS, decode_image, quiet_stderr
from legvs.errors import InputError

#: File extensions read as still images (anything else is opened as a video).
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp")


def read_image(path: str | Path) -> np.ndarray:
    """``(H, W, 3)`` uint8 RGB image of a PNG/JPEG/... file.

    Raises:
        InputError: missing or undecodable file.
    """
    import cv2

    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: expected an image or video file, got a directory (name its files)")
    if not p.is_file():
        raise InputError(f"{p}: expected an image or video file, got no such file")
    return cv2.cvtColor(decode_image(p, str(p)), cv2.COLOR_BGR2RGB)


#: Camera indices ``cv2.VideoCapture`` is asked for (a negative index selects "any"
#: backend-chosen device, which some OpenCV builds crash on).
MAX_CAMERA_INDEX = 63


def _capture_frames(cap: Any, label: str, what: str, limit: int | None) -> Iterator[np.ndarray]:
    import cv2

    w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    if w * h > MAX_IMAGE_PIXELS:
        cap.release()
        raise InputError(
            f"{label}: expected frames of at most {MAX_IMAGE_PIXELS} pixels, got {w}x{h}"
        )
    k = 0
    try:
        while limit is None or k < limit:
            with quiet_stderr():
                ok, bgr = cap.read()
            if not ok or bgr is None:
                if k == 0:
                    raise InputError(
                        f"{label}: expected {what} with frames, got none (it ends "
                        "before its first frame)"
                    )
                if what == "a camera":
                    wanted = f"{limit} frames" if limit is not None else "frames until Ctrl-C"
                    raise InputError(f"{label}: expected {wanted}, got {k} (the stream ended)")
                return
            yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            k += 1
    finally:
        cap.release()


def frames(
    inputs: list[str],
    camera: int | None = None,
    limit: int | None = None,
    image_topic: str | None = None,
) -> Iterator[tuple[str, np.ndarray]]:
    """``(label, RGB frame)`` of every input in order: images, video files, ROS 2 bags
    (their ``image_topic``, :func:`legvs.real.rosbag.bag_frames`), then a camera.

    ``limit`` caps the number of frames taken from each video, bag and from the camera.

    Raises:
        InputError: see the module docstring.
    """
    import cv2

    from legvs.real.rosbag import bag_frames, is_bag

    for name in inputs:
        p = Path(name)
        if is_bag(p):
            for f in bag_frames(p, image_topic, limit):
                yield f.label, f.image
            continue
        if p.suffix.lower() in IMAGE_EXTENSIONS or not p.is_file():
            yield name, read_image(p)
            continue
        with quiet_stderr():
            cap = cv2.VideoCapture(str(p))
        if not cap.isOpened():
            raise InputError(f"{p}: expected a readable video file, got data OpenCV cannot open")
        for k, rgb in enumerate(_capture_frames(cap, str(p), "a video", limit)):
            yield f"{name}#{k}", rgb
    if camera is not None:
        if isinstance(camera, bool) or not 0 <= camera <= MAX_CAMERA_INDEX:
            raise InputError(
                f"--camera: expected a camera index in 0..{MAX_CAMERA_INDEX}, got {camera}"
            )
        with quiet_stderr():
            cap = cv2.VideoCapture(camera)
        if not cap.isOpened():
            raise InputError(
                f"--camera {camera}: expected an existing camera, got none at index {camera}"
            )
        for k, rgb in enumerate(_capture_frames(cap, f"--camera {camera}", "a camera", limit)):
            yield f"camera{camera}#{k}", rgb
