"""``legvs detect``: the target of a scenario measured in images, videos or a camera.

::

    legvs detect IMAGE_OR_VIDEO... --calibration FILE --target SCENARIO [--json]
    legvs detect --camera N --calibration FILE --target SCENARIO --json

Each frame is segmented and measured by the scenario's :class:`legvs.real.servo.Servo` (so
``legvs detect`` and ``Servo.step`` see the same numbers): the detected image points in
pixels (``points_px``: dot centroids, or the region's centroid, in the frame as captured),
their undistorted normalized coordinates (``xy``), the feature names, ``s``, and ``L`` at the
plane ``(0, 0, 1/Z)`` with ``Z`` the scenario's desired depth (or ``--depth Z``, or
``--plane A,B,C``). ``s`` is taken relative to the goal of the scenario's desired pose (the
target projected there), or of a goal image (``--goal IMAGE``).

``--json`` prints one JSON object per frame, one line each (JSON Lines), with exactly the
keys ``frame`` (index over all inputs, in order, from 0), ``points_px``, ``xy``, ``names``,
``s``, ``L`` and ``status``: ``"ok"``, or ``"target_lost: <why>"`` (then ``points_px``,
``xy``, ``s`` and ``L`` are null), or ``"degenerate: <why>"`` when the features are
undefined. A frame without the target is not an error. A missing file, an unreadable image,
a video that ends before its first frame, a camera index that does not exist (or a camera
stream that stops before ``--frames``) and a frame of another size than the calibration's
are: one line on stderr, exit status 2.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from legvs.cli import options as opts
from legvs.cli.console import write_stdout
from legvs.errors import DegenerateError, InputError, TargetLost
from legvs.real.frames import MAX_CAMERA_INDEX, frames, read_image

#: Most frames ``--frames`` asks for per video or camera.
MAX_FRAMES = 10**9

#: The keys of a ``--json`` line, in order.
JSON_KEYS = ("frame", "points_px", "xy", "names", "s", "L", "status")

NAME = "detect"
#: Not a servo command: the dispatch prints no compile notes.
COMPILES = False


def frame_record(servo: Any, index: int, rgb: np.ndarray, plane: np.ndarray | None) -> dict:
    """The JSON object of one frame (keys :data:`JSON_KEYS`)."""
    names = list(servo.goal.features.names())
    out: dict[str, Any] = dict.fromkeys(JSON_KEYS)
    out["frame"], out["names"] = index, names
    try:
        m, fv = servo.evaluate(rgb, plane)
    except TargetLost as exc:
        out["status"] = f"target_lost: {exc}"
        return out
    except DegenerateError as exc:
        out["status"] = f"degenerate: {exc}"
        return out
    out["points_px"], out["xy"] = m.uv.tolist(), m.xy.tolist()
    out["s"], out["L"], out["status"] = fv.s.tolist(), fv.L.tolist(), "ok"
    return out


def draw_overlay(servo: Any, rgb: np.ndarray, record: dict, label: str) -> np.ndarray:
    """``rgb`` (BGR copy) with the detections (red circles) and the goal (green crosses)."""
    import cv2

    img = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    goal = servo.calibration.distort_points(servo.goal.xy_star)
    for u, v in goal:
        cv2.drawMarker(img, (round(u), round(v)), (0, 160, 0), cv2.MARKER_CROSS, 12)
    for u, v in record["points_px"] or []:
        cv2.circle(img, (round(u), round(v)), 6, (0, 0, 255), 1, cv2.LINE_AA)
    text = f"{record['frame']} {label}: {record['status'][:60]}"
    cv2.putText(img, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (200, 0, 0), 1, cv2.LINE_AA)
    return img


def write_overlay(png: Path, bgr: np.ndarray) -> None:
    """Write one overlay frame as PNG: encoded in memory, then written atomically and never
    through a link (:func:`legvs.records.files.write_bytes`; a link planted at its name is
    replaced, its target untouched).

    Raises:
        InputError: the frame cannot be encoded or the folder written.
    """
    import cv2

    from legvs.records.files import write_bytes

    try:
        ok, data = cv2.imencode(".png", bgr)
    except cv2.error:
        ok = False
    if not ok:
        raise InputError(f"{png}: expected an overlay frame that PNG can encode, got none")
    write_bytes(png, data.tobytes())  # InputError naming the file and the reason


def _parse_plane(args: argparse.Namespace) -> np.ndarray | None:
    if args.plane is not None and args.depth is not None:
        raise InputError("--plane/--depth: expected at most one of them, got both")
    if args.depth is not None:
        if not (args.depth > 0 and np.isfinite(args.depth)):
            raise InputError(f"--depth: expected a positive depth [m], got {args.depth}")
        return np.array([0.0, 0.0, 1.0 / args.depth])
    if args.plane is not None:
        try:
            p = np.array([float(x) for x in args.plane.split(",")])
        except ValueError:
            p = np.zeros(0)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or p[2] <= 0:
            raise InputError(f"--plane: expected A,B,C with C = 1/Z > 0 [1/m], got {args.plane!r}")
        return p
    return None


def main(args: argparse.Namespace) -> int:
    """``legvs detect``: see the module docstring."""
    from legvs.real.servo import Servo
    from legvs.vision.segment import VisionConfig

    if not args.inputs and args.camera is None:
        raise InputError("detect: expected IMAGE_OR_VIDEO files or --camera N, got neither")
    if args.frames is not None and args.frames < 1:
        raise InputError(f"--frames: expected an integer >= 1, got {args.frames}")
    vision = None  # the scenario's vision settings, as legvs run
    if args.threshold is not None:
        threshold: float | str = args.threshold
        if threshold != "otsu":
            try:
                threshold = float(threshold)
            except ValueError:
                raise InputError(
                    f"--threshold: expected 0..255 or otsu, got {threshold!r}"
                ) from None
        vision = VisionConfig(threshold=threshold)
    plane = _parse_plane(args)
    from legvs.real.rosbag import input_calibration  # a bag's CameraInfo, a --stream

    calibration = input_calibration(
        args.inputs, args.calibration, args.image_topic, args.info_topic, args.stream
    )
    servo = Servo.from_scenario(args.target, calibration, args.set, args.centroid, vision)
    if args.goal:
        try:
            servo.teach(read_image(args.goal), plane)
        except TargetLost as exc:
            raise InputError(
                f"{args.goal}: expected the target in the goal image, got: {exc}"
            ) from None
    overlay = Path(args.overlay) if args.overlay else None
    if overlay is not None:
        from legvs.records.files import make_folder

        make_folder(overlay, "overlay folder")
    try:
        inputs = frames(args.inputs, args.camera, args.frames, args.image_topic)
        for index, (label, rgb) in enumerate(inputs):
            rec = frame_record(servo, index, rgb, plane)
            write_stdout(json.dumps(rec) + "\n" if args.json else _text(rec, label))
            if overlay is not None:
                write_overlay(
                    overlay / f"frame_{index:06d}.png", draw_overlay(servo, rgb, rec, label)
                )
    except KeyboardInterrupt:
        return 130
    return 0


def _text(rec: dict, label: str) -> str:
    lines = [f"frame {rec['frame']} ({label}): {rec['status']}"]
    if rec["status"] == "ok":
        fmt = ", ".join
        lines.append("  points_px " + fmt(f"({u:.3f}, {v:.3f})" for u, v in rec["points_px"]))
        lines.append("  xy        " + fmt(f"({x:.5f}, {y:.5f})" for x, y in rec["xy"]))
        s = fmt(f"{n}={v:.6g}" for n, v in zip(rec["names"], rec["s"], strict=True))
        lines.append("  s         " + s)
        for n, row in zip(rec["names"], rec["L"], strict=True):
            lines.append(f"  L[{n}]".ljust(12) + " ".join(f"{x:10.4g}" for x in row))
    return "\n".join(lines) + "\n"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs detect`` on the ``legvs`` command line."""
    p = subparsers.add_parser(
        NAME,
        help="measure a scenario's target in images, videos or a camera",
        description="Segment the scenario's target in each frame and print the image points "
        "(pixels), their undistorted normalized coordinates, the features s and L. "
        "Exit 0 when every frame was read (a frame without the target prints target_lost), "
        "2 on bad input. See docs/real-robot.md.",
    )
    p.add_argument(
        "inputs",
        nargs="*",
        metavar="IMAGE_OR_VIDEO",
        help="PNG/JPEG images, videos, ROS 2 bags (a folder, .mcap or .db3)",
    )
    p.add_argument("--target", required=True, metavar="SCENARIO", help="scenario YAML file")
    p.add_argument(
        "--calibration",
        metavar="FILE",
        help="OpenCV (YAML/XML) or ROS camera_info calibration (default: the scenario's "
        "camera.calibration, else its resolution and fovy_deg)",
    )
    from legvs.cli.recording import add_bag_arguments

    add_bag_arguments(p)
    p.add_argument("--json", action="store_true", help="one JSON object per frame (JSON Lines)")
    p.add_argument(
        "--camera",
        type=opts.integer(0, MAX_CAMERA_INDEX, f"a camera index in 0..{MAX_CAMERA_INDEX}"),
        metavar="N",
        help="read camera N (cv2.VideoCapture)",
    )
    p.add_argument(
        "--frames",
        type=opts.integer(1, MAX_FRAMES),
        metavar="N",
        help="at most N frames per video/camera",
    )
    p.add_argument("--depth", type=float, metavar="Z", help="L at a parallel plane at Z [m]")
    p.add_argument("--plane", metavar="A,B,C", help="L at the plane 1/Z = A x + B y + C")
    p.add_argument(
        "--goal",
        metavar="IMAGE",
        help="s* from this goal image (default: the scenario's desired pose)",
    )
    p.add_argument("--overlay", metavar="DIR", help="write each frame with the detections drawn")
    p.add_argument(
        "--centroid",
        choices=["weighted", "binary"],
        help="dot centroids: grey-level weighted or of the thresholded pixels (default: the "
        "scenario's vision.centroid, as legvs run)",
    )
    p.add_argument(
        "--threshold",
        help="ink threshold 0..255 or otsu (default: the scenario's vision.threshold)",
    )
    opts.add_set_option(p)
