"""``legvs replay``: recorded frames through the scenario's servo, as a robot loop would see them.

::

    legvs replay BAG_OR_FRAMES... --target SCENARIO [--bag OUT] [--out DIR]

Each frame (images, videos, or a ROS 2 bag's camera topic with its ``CameraInfo``, see
:mod:`legvs.real.rosbag`) goes through :meth:`legvs.real.servo.Servo.step` once, in order,
stamped with its capture time (a bag's header stamps; else the frame's index times the
scenario's period). The record is written like ``legvs run`` (``summary.json``,
``trajectory.npz/.csv``, plots) into ``--out``; ``--bag OUT`` also writes the twists the
servo sent, ``s``, ``s - s*`` and the status to a new bag (``TwistStamped`` in the frames'
optical frame, stamped like the frames). A replay does not move the camera: after the first
frame the twists are those the servo would have sent along the recorded motion.

Exit status: 0 converged, 1 not converged (or the frames ended first), 2 invalid input,
130 interrupted.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from legvs.cli import options as opts
from legvs.cli.console import exit_code, print_summary
from legvs.errors import InputError, TargetLost

NAME = "replay"
#: The dispatch says what this command compiled (a servo command).
COMPILES = True


def stamped_frames(
    inputs: list[str], topic: str | None, limit: int | None
) -> Iterator[tuple[str, np.ndarray, int | None, str]]:
    """``(label, frame, stamp [ns] or None, frame_id)`` of every input, in order."""
    from legvs.real.frames import frames
    from legvs.real.rosbag import bag_frames, is_bag

    for name in inputs:
        if is_bag(name):
            for f in bag_frames(name, topic, limit):
                yield f.label, f.image, f.stamp_ns, f.frame_id
        else:
            for label, rgb in frames([name], None, limit):
                yield label, rgb, None, ""


def main(args: argparse.Namespace) -> int:
    """``legvs replay``: see the module docstring."""
    from legvs.cli.console import Progress
    from legvs.cli.recording import ServoRecordings
    from legvs.real.frames import read_image
    from legvs.real.rosbag import input_calibration
    from legvs.real.servo import Servo

    if args.frames is not None and args.frames < 1:
        raise InputError(f"--frames: expected an integer >= 1, got {args.frames}")
    calibration = input_calibration(
        args.inputs, args.calibration, args.image_topic, args.info_topic, args.stream
    )
    servo = Servo.from_scenario(args.target, calibration, args.set, args.centroid)
    if args.goal:
        try:
            servo.teach(read_image(args.goal))
        except TargetLost as exc:
            raise InputError(
                f"{args.goal}: expected the target in the goal image, got: {exc}"
            ) from None
    out = Path(args.out) if args.out else Path("runs") / f"replay-{time.strftime('%Y%m%d-%H%M%S')}"
    recordings = ServoRecordings(args, servo, "legvs replay", frame_id=None)
    bar = Progress("replay", quiet=args.quiet, unit="frames")
    t0: int | None = None
    try:
        for k, (_, frame, stamp, frame_id) in enumerate(
            stamped_frames(args.inputs, args.image_topic, args.frames)
        ):
            recordings.open_bag(frame_id)  # the bag's frame id: the first frame's
            if stamp is None:
                stamp = round(k * servo.config.dt * 1e9)
            t0 = stamp if t0 is None else t0
            servo.step(frame, t=(stamp - t0) * 1e-9, stamp_ns=stamp)
            bar(k, None, servo.message)
    except KeyboardInterrupt:
        servo.message = "interrupted by the user"
        raise
    finally:
        bar.done()
        bag = recordings.bag
        recordings.close()
        summary = servo.save(out)
    print_summary(summary, out)
    if bag is not None:
        print(f"bag        {args.bag}/ ({bag.count} twists)")
    return exit_code(str(summary["status"]))


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs replay`` on the ``legvs`` command line."""
    from legvs.cli.recording import add_arguments as add_recordings
    from legvs.cli.recording import add_bag_arguments

    p = subparsers.add_parser(
        NAME,
        help="recorded frames (a ROS 2 bag, images, videos) through the scenario's servo",
        description="Step the scenario's servo once per recorded frame and write its record "
        "(and, with --bag, the twists it sent as a ROS 2 bag). See docs/real-robot.md.",
    )
    p.add_argument(
        "inputs",
        nargs="+",
        metavar="BAG_OR_FRAMES",
        help="ROS 2 bags (a folder, .mcap or .db3), images or videos, in order",
    )
    p.add_argument("--target", required=True, metavar="SCENARIO", help="scenario YAML file")
    p.add_argument(
        "--calibration",
        metavar="FILE",
        help="OpenCV or ROS calibration file (default: the bag's CameraInfo, else the "
        "scenario's camera)",
    )
    add_bag_arguments(p)
    p.add_argument("--goal", metavar="IMAGE", help="s* from this goal image")
    p.add_argument(
        "--centroid",
        choices=["weighted", "binary"],
        help="dot centroids (default: the scenario's vision.centroid)",
    )
    p.add_argument(
        "--frames", type=opts.integer(1, 10**9), metavar="N", help="at most N frames per input"
    )
    p.add_argument("--out", help="output directory (default runs/replay-<time>/)")
    add_recordings(p)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    opts.add_set_option(p)
