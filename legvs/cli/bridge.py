"""``legvs bridge``: servo a ROS 2 robot live over Zenoh (:mod:`legvs.real.bridge`).

::

    legvs bridge --target SCENARIO --connect tcp/ROBOT:7447 [--image-topic T] [--twist-topic T]

Subscribes to the camera's Image (or ``.../compressed``) and CameraInfo topics, steps the
scenario's servo on each newest frame and publishes ``geometry_msgs/msg/TwistStamped`` on
``--twist-topic``; a zero twist when the target is lost, when frames stop, and when the
command ends (Ctrl-C). ``--bag`` and ``--rerun`` record what it did. See docs/real-robot.md.
"""

from __future__ import annotations

import argparse
import time

from legvs.cli import options as opts
from legvs.errors import InputError

NAME = "bridge"
#: The dispatch says what this command compiled (a servo command).
COMPILES = True


def main(args: argparse.Namespace) -> int:
    """``legvs bridge``: see the module docstring."""
    from legvs.camera.calibration import from_camera_info, load_calibration
    from legvs.cli.console import Progress, exit_code
    from legvs.cli.recording import ServoRecordings
    from legvs.real.bridge import BridgeConfig, ZenohBridge, serve
    from legvs.real.rosbag import stream_of
    from legvs.real.servo import Servo

    config = BridgeConfig(
        tuple(args.connect or ("tcp/127.0.0.1:7447",)),
        (),
        args.domain,
        args.image_topic,
        "" if args.calibration else args.info_topic,
        args.twist_topic,
        args.frame_timeout,
    )
    until = None if args.duration is None else time.monotonic() + args.duration
    with ZenohBridge(config) as bridge:
        if args.calibration:
            cal = load_calibration(args.calibration, args.stream or stream_of(args.image_topic))
        else:
            msg = bridge.wait_calibration(args.info_timeout)
            if msg is None:
                raise InputError(
                    f"--info-topic {args.info_topic}: expected a CameraInfo within "
                    f"{args.info_timeout:g} s, got none (or give --calibration FILE)"
                )
            stream = args.stream or stream_of(args.image_topic)  # image_rect*: P
            cal = from_camera_info(msg, args.info_topic, stream)
        servo = Servo.from_scenario(args.target, cal, args.set)
        recordings = ServoRecordings(args, servo, "legvs bridge")
        bar = Progress("bridge", quiet=args.quiet, unit="frames")
        try:
            for k, _, status in serve(bridge, servo, args.frames, until):
                if k >= 0:
                    bar(k, args.frames, status)
                for reason in bridge.errors()[:1]:
                    print(f"legvs bridge: skipped a frame: {reason}")
        finally:
            bar.done()
            recordings.close()
    if args.out:
        servo.save(args.out)
    print(f"bridge     {servo.status}: {servo.message} ({bridge.sent} twists sent)")
    return exit_code(servo.status)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs bridge`` on the ``legvs`` command line."""
    from legvs.cli.recording import add_arguments as add_recordings

    p = subparsers.add_parser(
        NAME,
        help="servo a ROS 2 robot live over Zenoh (rmw_zenoh): Image in, TwistStamped out",
        description="Subscribe to a camera's Image and CameraInfo through the robot's Zenoh "
        "router, step the scenario's servo on each frame and publish TwistStamped; zero twist "
        "when the target is lost, frames stop, or on Ctrl-C. See docs/real-robot.md.",
    )
    p.add_argument("--target", required=True, metavar="SCENARIO", help="scenario YAML file")
    p.add_argument(
        "--connect",
        action="append",
        metavar="ENDPOINT",
        help="the robot's Zenoh router, e.g. tcp/192.168.1.2:7447 (default tcp/127.0.0.1:7447)",
    )
    p.add_argument("--domain", type=opts.integer(0, 232), default=0, help="ROS_DOMAIN_ID")
    p.add_argument("--image-topic", default="/camera/image_raw", help="Image (or .../compressed)")
    p.add_argument("--info-topic", default="/camera/camera_info", help="CameraInfo topic")
    p.add_argument("--twist-topic", default="/legvs/twist", help="where the twists go")
    p.add_argument("--calibration", metavar="FILE", help="calibration file instead of CameraInfo")
    p.add_argument("--stream", choices=["raw", "rectified"], help="raw (K, D) or rectified (P)")
    seconds = opts.number(0.0, 1e7, lo_open=True)  # finite, positive, bounded [s]
    p.add_argument("--frame-timeout", type=seconds, default=0.5, help="[s] without frames: stop")
    p.add_argument("--info-timeout", type=seconds, default=10.0, help="[s] to wait for CameraInfo")
    p.add_argument("--frames", type=opts.integer(1, 10**9), metavar="N", help="stop after N frames")
    p.add_argument("--duration", type=seconds, metavar="S", help="stop after S seconds")
    p.add_argument("--out", help="write the servo's record here at the end")
    add_recordings(p)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    opts.add_set_option(p)
