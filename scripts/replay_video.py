"""Replay a video file through legvs.Servo, as a robot loop would call it frame by frame.

    legvs run scenarios/er2.yaml --video --out /tmp/er2      # writes camera_raw.mp4 too
    python scripts/replay_video.py /tmp/er2/camera_raw.mp4 --target scenarios/er2.yaml \
        --out /tmp/er2-replay

Prints the status, |s - s*| and the camera twist of each frame, then writes the record
like ``legvs run`` (summary.json, trajectory.npz/.csv, scenario.yaml, run.png) into --out.
The twists are those the servo would have sent; a replay does not move the camera, so after
the first frame they are the ones of the recorded motion, not of a closed loop. With a
real camera, ``--calibration cam.yaml`` gives its calibration file (OpenCV or ROS), and
``--goal goal.png`` an image taken at the desired pose (default: the scenario's desired pose).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from legvs import LegvsError, Servo, frames, read_image


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("video", help="video file (or images) to replay")
    ap.add_argument("--target", required=True, help="scenario YAML file")
    ap.add_argument("--calibration", help="calibration file (default: the scenario's camera)")
    ap.add_argument("--goal", help="goal image (default: the scenario's desired pose)")
    ap.add_argument("--centroid", default="weighted", choices=["weighted", "binary"])
    ap.add_argument("--out", default="runs/replay", help="output directory")
    args = ap.parse_args()
    try:
        servo = Servo.from_scenario(args.target, args.calibration, centroid=args.centroid)
        if args.goal:
            servo.teach(read_image(args.goal))
        for k, (_, frame) in enumerate(frames([args.video])):
            v_c = servo.step(frame)  # (6,) camera twist, camera frame [m/s, rad/s]
            err = "n/a" if servo.error is None else f"{np.linalg.norm(servo.error):.3e}"
            twist = " ".join(f"{x:+.4f}" for x in v_c)
            print(f"{k:4d} {servo.status:11s} |s - s*| = {err}  v_c = [{twist}]")
        summary = servo.save(Path(args.out))
    except LegvsError as exc:
        print(f"replay_video: {exc}", file=sys.stderr)
        return 2
    print(f"{summary['iterations']} frames measured; written {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
