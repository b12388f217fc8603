"""The real-camera walkthrough, end to end, with the simulated arm standing in for your
robot and its rendered frames for your camera.

    python examples/real_camera.py [--scenario scenarios/er2.yaml] [--frames N] [--out DIR]

1. The arm is placed at the goal and a goal image is rendered and written to disk, as you
   would photograph the target from the desired pose.
2. Each iteration renders a frame, writes it to disk as a PNG, reads it back (the file is
   all a real camera gives), and hands it to ``legvs.Servo.step`` with the sample
   calibration ``examples/sim_camera.yaml``; the twist it returns drives the arm, as your
   robot's velocity interface would (docs/real-robot.md).
3. ``legvs detect`` measures the first and last frames from the files, as you would check
   your camera before servoing.

The servo knows nothing the real camera would not: no pose, no plane (it uses the target
parallel at the desired depth), only frames and the calibration. It stops where its error
stops decreasing (``control.stall_window``: on frames, ``|s - s*|`` levels off at the
measurement's own jitter), at most ``--frames`` frames (default: the scenario's
``control.max_iterations``). Exit status 0 when the servo converged, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import cv2

import legvs
from legvs.real.frames import read_image
from legvs.runs import build
from legvs.vision.segment import area_resize

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenario", default=str(HERE.parent / "scenarios" / "er2.yaml"))
    ap.add_argument("--calibration", default=str(HERE / "sim_camera.yaml"))
    ap.add_argument(
        "--frames", type=int, default=None, help="most frames (default: control.max_iterations)"
    )
    ap.add_argument("--out", default="runs/real-camera-example", help="output folder")
    args = ap.parse_args(argv)
    out = Path(args.out)
    (out / "frames").mkdir(parents=True, exist_ok=True)

    # The stand-in robot and camera: the scenario's arm, rendering frames.
    exp = build.prepare(legvs.load_scenario(args.scenario), args.scenario)
    robot = exp.plan.build(exp.features.moment_order())

    def photograph(name: str) -> Path:
        frame = area_resize(robot.render(), robot.intrinsics)  # the camera's resolution
        path = out / "frames" / name
        cv2.imwrite(str(path), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        return path

    servo = legvs.Servo.from_scenario(args.scenario, calibration=args.calibration)
    try:
        robot.reset(exp.plan.goal)
        goal = photograph("goal.png")
        servo.teach(read_image(goal))  # the goal, taught by showing
        robot.reset(exp.plan.start)
        written = []
        for k in range(args.frames or exp.config.max_iterations):
            written.append(photograph(f"frame_{k:04d}.png"))
            v_c = servo.step(read_image(written[-1]))  # (6,) twist, camera frame
            if servo.status not in ("ready", "running"):
                break
            robot.step(v_c, exp.config.dt)  # your robot: send the camera twist
        summary = servo.save(out / "record")
    finally:
        robot.close()
    print(f"servo: {summary['status']} after {summary['iterations']} frames ({servo.message})")

    # What `legvs detect` sees in the first and last frames, from the files.
    cmd = [sys.executable, "-m", "legvs", "detect", str(written[0]), str(written[-1])]
    cmd += ["--target", args.scenario, "--calibration", args.calibration]
    cmd += ["--goal", str(goal), "--json"]
    detected = subprocess.run(cmd, capture_output=True, text=True, check=True)
    for line in detected.stdout.splitlines():
        rec = json.loads(line)
        if rec["s"] is None:
            print(f"detect: frame {rec['frame']}: {rec['status']}")
            continue
        err = sum((s - g) ** 2 for s, g in zip(rec["s"], servo.goal.s_star, strict=True)) ** 0.5
        print(f"detect: frame {rec['frame']}: {rec['status']}, |s - s*| = {err:.3g}")
    print(f"written    {out}/ (frames/, record/)")
    return 0 if summary["status"] == "converged" else 1


if __name__ == "__main__":
    sys.exit(main())
