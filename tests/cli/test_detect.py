"""``legvs detect`` and the measurement of a target in frames that legvs did not render.

The frames are drawn here with OpenCV: the target's 3-D points are projected through a known
camera matrix and lens distortion with ``cv2.projectPoints``, and dots (filled circles) or
the filled polygon are drawn at 8x resolution and area-averaged (``cv2.INTER_AREA``), i.e.
anti-aliased by supersampling. The truth is the projection without distortion.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import yaml

from legvs.camera.calibration import Calibration, write_opencv, write_ros
from legvs.cli import features_json as protocol
from legvs.cli import main as cli
from legvs.real.servo import Servo

K = np.array([[500.0, 0.0, 321.3], [0.0, 502.0, 238.6], [0.0, 0.0, 1.0]])
DISTORTION = np.array([-0.25, 0.08, 0.0005, -0.001, 0.0])
PENTAGON = [[-0.12, 0.08], [0.1, 0.05], [0.15, -0.1], [0.0, -0.02], [-0.1, -0.12]]
SS = 8  # supersampling factor
SHIFT = 4  # fractional bits of OpenCV's drawing coordinates


def _hi(uv: np.ndarray) -> np.ndarray:
    """Pixel coordinates -> fixed-point coordinates of the 8x image (pixel centres)."""
    return np.round((SS * np.asarray(uv) + (SS - 1) / 2) * 2**SHIFT).astype(np.int32)


def draw(kind: str, points3d: np.ndarray, rvec, tvec, dist, radius_px: float = 6.5):
    """An RGB frame of the target drawn at a pose, and the true undistorted ``xy``."""
    big = np.full((480 * SS, 640 * SS), 255, np.uint8)
    zeros = np.zeros(5)
    truth = cv2.projectPoints(points3d, rvec, tvec, np.eye(3), zeros)[0].reshape(-1, 2)
    if kind == "points":
        uv = cv2.projectPoints(points3d, rvec, tvec, K, dist)[0].reshape(-1, 2)
        for c in _hi(uv):
            cv2.circle(
                big, tuple(map(int, c)), round(SS * radius_px * 2**SHIFT), 0, -1, cv2.LINE_8, SHIFT
            )
    else:  # the polygon's edges, densely sampled in 3-D, through the distortion
        t = np.linspace(0.0, 1.0, 200, endpoint=False)[:, None]
        edges = [a + (b - a) * t for a, b in zip(points3d, np.roll(points3d, -1, 0), strict=True)]
        uv = cv2.projectPoints(np.concatenate(edges), rvec, tvec, K, dist)[0].reshape(-1, 2)
        cv2.fillPoly(big, [_hi(uv)], 0, cv2.LINE_8, SHIFT)
        x, y = truth[:, 0], truth[:, 1]  # the region's centroid (shoelace formulas)
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        cross = x * y1 - x1 * y
        area = cross.sum() / 2
        truth = np.array([[((x + x1) * cross).sum(), ((y + y1) * cross).sum()]]) / (6 * area)
    small = cv2.resize(big, (640, 480), interpolation=cv2.INTER_AREA)
    return np.repeat(small[..., None], 3, axis=2), truth


def scenario_file(tmp_path, kind: str, calibration: str | None = None):
    target = {"shape": "quadrilateral", "kind": "points"}
    if kind == "region":
        target = {"shape": "custom", "kind": "region", "points": PENTAGON}
    data = {"backend": "kinematic", "target": target, "desired": {"depth": 0.8}}
    data["vision"] = {"centroid": "weighted"}  # sub-pixel dots in anti-aliased camera frames
    if calibration:
        data["camera"] = {"calibration": calibration}
    path = tmp_path / f"{kind}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def target_3d(kind: str) -> np.ndarray:
    from legvs.targets import QUADRILATERAL

    pts = np.array(PENTAGON if kind == "region" else QUADRILATERAL)
    return np.c_[pts, np.zeros(len(pts))]


POSES = [((0.15, -0.2, 0.35), (-0.04, 0.06, 0.85)), ((-0.25, 0.1, -0.6), (-0.05, 0.17, 0.9))]


@pytest.mark.parametrize("fmt", ["opencv", "ros"])
@pytest.mark.parametrize("kind", ["points", "region"])
@pytest.mark.parametrize("distorted", [False, True])
def test_detected_xy_matches_the_drawn_truth(tmp_path, fmt, kind, distorted):
    dist = DISTORTION if distorted else np.zeros(5)
    cal_path = tmp_path / ("cam.yml" if fmt == "opencv" else "cam.yaml")
    (write_opencv if fmt == "opencv" else write_ros)(cal_path, Calibration(K, dist, 640, 480))
    servo = Servo.from_scenario(scenario_file(tmp_path, kind), calibration=cal_path)
    tol = 0.1 if distorted else 0.05  # [px]
    for rvec, tvec in POSES:
        frame, truth = draw(kind, target_3d(kind), np.array(rvec), np.array(tvec), dist)
        m, _ = servo.evaluate(frame)
        err = np.linalg.norm(m.xy[:, None] - truth[None], axis=2).min(axis=0) * K[0, 0]
        assert len(m.xy) == len(truth) and err.max() < tol, err


def test_binary_centroids_are_worse_than_weighted(tmp_path):
    """The reason for the weighted default (DESIGN: binary centroids are off ~0.1 px)."""
    cal = Calibration(K, np.zeros(5), 640, 480)
    weighted = Servo.from_scenario(scenario_file(tmp_path, "points"), calibration=cal)
    binary = Servo.from_scenario(scenario_file(tmp_path, "points"), cal, centroid="binary")
    errs = {}
    for name, servo in (("weighted", weighted), ("binary", binary)):
        e = []
        for rvec, tvec in POSES:
            frame, truth = draw(
                "points", target_3d("points"), np.array(rvec), np.array(tvec), 0 * DISTORTION
            )
            xy = servo.evaluate(frame)[0].xy
            e.append(np.linalg.norm(xy[:, None] - truth[None], axis=2).min(axis=0).max() * K[0, 0])
        errs[name] = max(e)
    assert errs["weighted"] < 0.5 * errs["binary"], errs


def run_detect(capsys, *argv):
    rc = cli.main(["detect", *map(str, argv)])
    out, err = capsys.readouterr()
    return rc, out, err


def test_json_lines_agree_with_legvs_features(tmp_path, capsys):
    cal_path = tmp_path / "cam.yaml"
    write_ros(cal_path, Calibration(K, DISTORTION, 640, 480))
    sc = scenario_file(tmp_path, "points", "cam.yaml")  # camera.calibration, no --calibration
    images = []
    for i, (rvec, tvec) in enumerate(POSES):
        frame, _ = draw("points", target_3d("points"), np.array(rvec), np.array(tvec), DISTORTION)
        images.append(tmp_path / f"f{i}.png")
        cv2.imwrite(str(images[-1]), frame)
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640, 3), 255, np.uint8))
    rc, out, err = run_detect(
        capsys,
        *images,
        blank,
        "--target",
        sc,
        "--json",
        "--depth",
        0.7,
        "--overlay",
        tmp_path / "ov",
    )
    assert rc == 0 and err == ""
    lines = [json.loads(line) for line in out.splitlines()]
    assert [r["frame"] for r in lines] == [0, 1, 2]
    assert all(list(r) == ["frame", "points_px", "xy", "names", "s", "L", "status"] for r in lines)
    assert lines[2]["status"].startswith("target_lost: expected 4 dots") and lines[2]["s"] is None
    assert sorted(p.name for p in (tmp_path / "ov").iterdir()) == [
        f"frame_00000{i}.png" for i in range(3)
    ]
    # The goal: the target projected at the desired pose (parallel, centred, Z* = 0.8 m).
    from legvs.targets import QUADRILATERAL

    xy_star = (QUADRILATERAL - QUADRILATERAL.mean(axis=0)) / 0.8
    for rec in lines[:2]:
        assert rec["status"] == "ok" and len(rec["points_px"]) == 4
        req = {
            "set": "legendre",
            "kind": "points",
            "points": rec["xy"],
            "plane": [0, 0, 1 / 0.7],
            "desired": {"points": xy_star.tolist(), "plane": [0, 0, 1 / 0.8], "z": 0.8},
        }
        ref = protocol.evaluate_request(req)
        assert rec["names"] == ref["names"]
        assert np.allclose(rec["s"], ref["s"], rtol=1e-12, atol=1e-12)
        assert np.allclose(rec["L"], ref["L"], rtol=1e-12, atol=1e-12)
    # The text output shows the same frames.
    rc, out, _ = run_detect(capsys, images[0], "--target", sc, "--calibration", cal_path)
    assert rc == 0 and out.startswith("frame 0 (") and "s         xn=" in out


def test_video_files_and_errors_exit_2_with_one_line(tmp_path, capsys):
    sc = scenario_file(tmp_path, "points")
    frames = [
        draw("points", target_3d("points"), np.array(r), np.array(t), np.zeros(5))[0]
        for r, t in POSES
    ]
    cal = tmp_path / "cam.yaml"
    write_ros(cal, Calibration(K, np.zeros(5), 640, 480))
    video = tmp_path / "clip.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (640, 480))
    for f in frames * 2:
        w.write(f)
    w.release()
    rc, out, _ = run_detect(capsys, video, "--target", sc, "--calibration", cal, "--json")
    lines = [json.loads(line) for line in out.splitlines()]
    assert rc == 0 and len(lines) == 4 and all(r["status"] == "ok" for r in lines)
    rc, out, _ = run_detect(
        capsys, video, "--target", sc, "--calibration", cal, "--json", "--frames", 1
    )
    assert rc == 0 and len(out.splitlines()) == 1
    garbage = tmp_path / "garbage.png"
    garbage.write_bytes(b"not an image" * 50)
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"not a video" * 50)
    empty = tmp_path / "empty.avi"  # a video that ends before its first frame
    cv2.VideoWriter(str(empty), cv2.VideoWriter_fourcc(*"MJPG"), 10, (640, 480)).release()
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.full((240, 320, 3), 255, np.uint8))
    bad_cal = tmp_path / "bad.yaml"
    bad_cal.write_text("image_width: 640\nimage_height: 480\ncamera_matrix: {data: [1, 2, 3]}\n")
    cases = [
        (
            [tmp_path / "missing.png"],
            "missing.png: expected an image or video file, got no such file",
        ),
        ([garbage], "garbage.png: expected a readable image"),
        ([broken], "broken.mp4: expected a readable video"),
        ([empty], "empty.avi: expected"),
        (["--camera", 42], "--camera 42: expected an existing camera"),
        ([small], "image_width/image_height: expected frames of the calibrated size 640x480"),
        ([small, "--calibration", bad_cal], "bad.yaml: camera_matrix.data: expected 9 finite"),
        ([small, "--depth", -1], "--depth: expected a positive depth"),
    ]
    for args, words in cases:
        extra = [] if "--calibration" in args else ["--calibration", cal]
        rc, out, err = run_detect(capsys, *args, "--target", sc, *extra, "--json")
        assert rc == 2 and out == "", (args, out)
        assert len(err.strip().splitlines()) == 1 and words in err, (args, err)
