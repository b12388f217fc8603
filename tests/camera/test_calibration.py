"""Calibration files (OpenCV FileStorage YAML/XML, ROS camera_info), undistortion, scenarios."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from legvs.camera.calibration import (
    Calibration,
    load_calibration,
    write_opencv,
    write_ros,
)
from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.runs import build
from legvs.scenario import spec as scenario
from legvs.scenario.camera import camera_geometry

# As written by OpenCV's calibration sample (samples/cpp/calibration.cpp), abridged.
OPENCV_SAMPLE = """%YAML:1.0
---
calibration_time: "Mon Dec 14 10:00:00 2026"
nframes: 20
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 2.5e-02
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 6.5746697944293521e+02, 0., 3.1950000000000000e+02, 0.,
       6.5746697944293521e+02, 2.3950000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -4.1802327176423804e-01, 5.0715244063187526e-01, 0., 0.,
       -5.7843597214487474e-01 ]
avg_reprojection_error: 3.9e-01
"""

OPENCV_XML = """<?xml version="1.0"?>
<opencv_storage>
<image_width>640</image_width>
<image_height>480</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    6.5746697944293521e+02 0. 3.1950000000000000e+02 0.
    6.5746697944293521e+02 2.3950000000000000e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    -4.1802327176423804e-01 5.0715244063187526e-01 0. 0.
    -5.7843597214487474e-01</data></distortion_coefficients>
</opencv_storage>
"""

# As written by ROS camera_calibration (camera_info YAML).
ROS_SAMPLE = """image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [657.46697944, 0.0, 319.5, 0.0, 657.46697944, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.41802327, 0.50715244, 0.0, 0.0, -0.57843597]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [657.46697944, 0.0, 319.5, 0.0, 0.0, 657.46697944, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
"""

K_SAMPLE = np.array([[657.46697944, 0.0, 319.5], [0.0, 657.46697944, 239.5], [0.0, 0.0, 1.0]])
D_SAMPLE = np.array([-0.41802327, 0.50715244, 0.0, 0.0, -0.57843597])


@pytest.mark.parametrize(
    ("name", "text"),
    [("sample.yml", OPENCV_SAMPLE), ("sample.xml", OPENCV_XML), ("ros.yaml", ROS_SAMPLE)],
)
def test_the_three_formats_read_alike(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    cal = load_calibration(path)
    assert (cal.width, cal.height) == (640, 480) and cal.has_distortion
    assert np.allclose(cal.camera_matrix, K_SAMPLE, rtol=1e-9)
    assert np.allclose(cal.distortion, D_SAMPLE, rtol=1e-7)
    intr = cal.intrinsics()
    assert isinstance(intr, Intrinsics)
    assert (intr.px, intr.py, intr.u0, intr.v0) == pytest.approx(
        (657.46697944, 657.46697944, 319.5, 239.5)
    )


@pytest.mark.parametrize("suffix", ["yaml", "xml", "ros.yaml"])
def test_written_files_read_back(tmp_path, suffix):
    K = np.array([[600.0, 0, 318.7], [0, 602.5, 241.3], [0, 0, 1]])
    cal = Calibration(K, [-0.3, 0.1, 0.001, -0.002, 0.02], 640, 480)
    path = tmp_path / f"cam.{suffix}"
    (write_ros if suffix.startswith("ros") else write_opencv)(path, cal)
    back = load_calibration(path)
    assert np.array_equal(back.camera_matrix, cal.camera_matrix)
    assert np.array_equal(back.distortion, cal.distortion)
    assert (back.width, back.height) == (640, 480)


def test_undistortion_inverts_opencv_projection():
    import cv2

    K = np.array([[500.0, 0, 321.3], [0, 502.0, 238.6], [0, 0, 1]])
    d = np.array([-0.3, 0.1, 0.001, -0.002, 0.0])  # strong barrel distortion
    cal = Calibration(K, d, 640, 480)
    rng = np.random.default_rng(3)
    xy = rng.uniform([-0.65, -0.48], [0.65, 0.48], (400, 2))  # up to the image corners
    uv, _ = cv2.projectPoints(np.c_[xy, np.ones(len(xy))], np.zeros(3), np.zeros(3), K, d)
    back = cal.undistort_points(uv.reshape(-1, 2))
    assert np.abs(back - xy).max() * 500 < 1e-6  # [px]
    # OpenCV's default (5 fixed iterations) is measurably worse there.
    default = cv2.undistortPoints(uv, K, d).reshape(-1, 2)
    assert np.abs(default - xy).max() * 500 > 1e-3
    assert np.allclose(cal.distort_points(xy), uv.reshape(-1, 2), atol=1e-9)
    # Without distortion: the plain pinhole of legvs.camera.intrinsics.
    pin_cal = Calibration(K, np.zeros(5), 640, 480)
    assert np.allclose(pin_cal.undistort_points(uv[:, 0]), cal.intrinsics().to_normalized(uv[:, 0]))


BAD_ROS = [
    ("camera_matrix:\n  data: [0, 0, 320, 0, 500, 240, 0, 0, 1]", "camera_matrix", "focal lengths"),
    ("camera_matrix:\n  data: [500, 0, 320, 0, 500, 240]", "camera_matrix.data", "9 finite"),
    (
        "camera_matrix:\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
        "distortion_model: fov\ndistortion_coefficients: {data: [0, 0, 0, 0]}",
        "distortion_model",
        "plumb_bob",
    ),
    (
        "camera_matrix:\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
        "distortion_coefficients: {data: [0.1, 0.2]}",
        "distortion_coefficients.data",
        "5 finite",
    ),
    ("camera_matrix:\n  data: [500, 0, 900, 0, 500, 240, 0, 0, 1]", "camera_matrix", "principal"),
    ("camera_matrix:\n  data: [500, 3, 320, 0, 500, 240, 0, 0, 1]", "camera_matrix", "no skew"),
]


@pytest.mark.parametrize(("body", "key", "words"), BAD_ROS)
def test_malformed_ros_files_name_file_and_key(tmp_path, body, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text("image_width: 640\nimage_height: 480\n" + body + "\n")
    with pytest.raises(InputError) as info:
        load_calibration(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}:") and words in msg and "\n" not in msg


def test_malformed_opencv_files_name_file_and_key(tmp_path):
    path = tmp_path / "bad.yml"
    path.write_text(OPENCV_SAMPLE.replace("rows: 3\n   cols: 3", "rows: 1\n   cols: 9"))
    with pytest.raises(
        InputError, match=rf"^{path}: camera_matrix: expected a 3x3 matrix, got '1x9'"
    ):
        load_calibration(path)
    path.write_text(OPENCV_SAMPLE.replace("image_height: 480", "image_height: -480"))
    with pytest.raises(
        InputError, match=rf"^{path}: image_height: expected an integer in 1\.\.65536"
    ):
        load_calibration(path)
    path.write_text(OPENCV_SAMPLE.replace("image_width: 640\n", ""))
    with pytest.raises(InputError, match=rf"^{path}: image_width: expected a value, got 'missing"):
        load_calibration(path)
    path.write_text(
        OPENCV_SAMPLE.replace("6.5746697944293521e+02, 0., 3.195", "-6.57e+02, 0., 3.195")
    )
    with pytest.raises(InputError, match=rf"^{path}: camera_matrix: expected focal lengths"):
        load_calibration(path)
    with pytest.raises(InputError, match="expected a readable calibration file"):
        load_calibration(tmp_path / "missing.yaml")


def test_frame_size_must_match():
    cal = Calibration(K_SAMPLE, D_SAMPLE, 640, 480, "cam.yaml")
    cal.check_frame((480, 640, 3), "a.png")
    with pytest.raises(
        InputError, match=r"cam.yaml: image_width/image_height: .*640x480, got 320x240"
    ):
        cal.check_frame((240, 320), "a.png")


def test_scenario_calibration_key(tmp_path):
    (tmp_path / "cams").mkdir()
    K = np.array([[400.0, 0, 159.5], [0, 400.0, 119.5], [0, 0, 1]])
    write_ros(tmp_path / "cams" / "pinhole.yaml", Calibration(K, np.zeros(5), 320, 240))
    write_ros(tmp_path / "cams" / "lens.yaml", Calibration(K, [-0.2, 0, 0, 0, 0], 320, 240))
    path = tmp_path / "sc.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "backend": "kinematic",
                "target": {"shape": "square"},
                "camera": {"calibration": "cams/lens.yaml"},
            }
        )
    )
    sc = scenario.load(path)
    assert sc.camera.calibration == str((tmp_path / "cams" / "lens.yaml").resolve())
    prep = build.prepare(sc, str(path))
    assert (
        prep.plan.world.camera.intrinsics.px,
        prep.plan.world.camera.intrinsics.u0,
        prep.plan.world.camera.intrinsics.width,
    ) == (400.0, 159.5, 320)
    # The resolved file keeps working from the run directory's scenario.yaml.
    again = scenario.from_mapping(scenario.to_mapping(sc), str(tmp_path / "runs" / "x.yaml"))
    assert again.camera.calibration == sc.camera.calibration
    # MuJoCo renders a centred pinhole: the distorted calibration is refused, naming the key.
    with pytest.raises(InputError, match=r"sc.yaml: camera.calibration: .*mujoco backend"):
        scenario.load(path, ["backend=mujoco"])
    sc = scenario.load(path, ["backend=mujoco", "camera.calibration=cams/pinhole.yaml"])
    w, h, fovy = camera_geometry(sc.camera)
    assert Intrinsics.from_fovy(w, h, fovy) == Intrinsics(400.0, 400.0, 159.5, 119.5, 320, 240)
    with pytest.raises(
        InputError, match=r"sc.yaml: camera.calibration: .*nope.yaml: expected a readable"
    ):
        scenario.load(path, ["camera.calibration=nope.yaml"])


# -- hostile calibration files: bounded, one line each ------------------------------------
def _ros(tmp_path, body: str):
    path = tmp_path / "cam.yaml"
    path.write_text(body)
    return path


GOOD = "image_width: 640\nimage_height: 480\ncamera_matrix: {data: [500,0,320,0,500,240,0,0,1]}\n"


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (
            "a0: &a0 [1,1,1,1,1,1,1,1,1]\n"
            + "".join(f"a{i}: &a{i} [{','.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 8))
            + "image_width: *a7\n",
            "aliases are expanded",
        ),
        ("camera_matrix: " + "[" * 100_000 + "]" * 100_000 + "\n", "nesting too deep"),
        (GOOD + "distortion_model: [1, 2]\ndistortion_coefficients: {data: [0,0,0,0,0]}\n",
         "distortion_model"),
        (GOOD.replace("640", "1e20"), "image_width: expected an integer in 1..65536"),
        (GOOD.replace("500,0,320,0,500", "1e-300,0,320,0,1e-300"), "focal lengths"),
        (GOOD + "distortion_coefficients: {data: [1e300,0,0,0,0]}\n", "magnitudes at most"),
    ],
)  # fmt: skip
def test_hostile_ros_files_are_one_line_input_errors(tmp_path, body, message):
    with pytest.raises(InputError, match=message) as err:
        load_calibration(_ros(tmp_path, body))
    assert "\n" not in str(err.value) and len(str(err.value)) < 300


@pytest.mark.parametrize("special", ["/dev/zero", "fifo", "sparse"])
def test_calibrations_are_read_bounded(tmp_path, special):
    import os

    path = special
    if special == "fifo":
        path = tmp_path / "cam.yaml"
        os.mkfifo(path)
    elif special == "sparse":
        path = tmp_path / "cam.yaml"
        with open(path, "wb") as fh:
            fh.truncate(2 * 1024**3)
    with pytest.raises(InputError, match="calibration file"):
        load_calibration(path)


def test_a_rejected_opencv_file_says_what_the_parser_said(tmp_path):
    path = tmp_path / "cam.xml"
    path.write_text("<?xml version='1.0'?>\n<opencv_storage><camera_matrix type_id='x'>")
    with pytest.raises(InputError, match="expected a valid OpenCV FileStorage file") as err:
        load_calibration(path)
    assert "returned a result with an exception set" not in str(err.value)


# -- camera_info as ROS writes it: P, R, binning, ROI, the equidistant model --------------
# A stereo pair's right camera, fisheye lens, published binned 2x2 from a region.
ROS_FULL = {
    "image_width": 1280,
    "image_height": 960,
    "camera_name": "right",
    "camera_matrix": {
        "rows": 3, "cols": 3, "data": [812.5, 0.0, 641.2, 0.0, 810.25, 478.9, 0.0, 0.0, 1.0]
    },
    "distortion_model": "equidistant",
    "distortion_coefficients": {"rows": 1, "cols": 4, "data": [0.012, -0.034, 0.0051, -0.0012]},
    "rectification_matrix": {
        "rows": 3, "cols": 3,
        "data": [0.9998476951563913, 0.0, 0.01745240643728351, 0.0, 1.0, 0.0,
                 -0.01745240643728351, 0.0, 0.9998476951563913],
    },
    "projection_matrix": {
        "rows": 3, "cols": 4,
        "data": [700.0, 0.0, 630.5, -84.0, 0.0, 700.0, 470.5, 0.0, 0.0, 0.0, 1.0, 0.0],
    },
    "binning_x": 2,
    "binning_y": 2,
    "roi": {"x_offset": 64, "y_offset": 32, "height": 800, "width": 1024, "do_rectify": False},
}  # fmt: skip


def _write(tmp_path, data, name="cam.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_ros_camera_info_round_trips_every_field(tmp_path):
    cal = load_calibration(_write(tmp_path, ROS_FULL))
    assert (cal.model, cal.binning, cal.roi, cal.name) == (
        "equidistant",
        (2, 2),
        (64, 32, 1024, 800),
        "right",
    )
    write_ros(tmp_path / "back.yaml", cal)
    assert yaml.safe_load((tmp_path / "back.yaml").read_text()) == ROS_FULL
    # a plain file keeps camera_calibration's keys only
    write_ros(
        tmp_path / "plain.yaml", load_calibration(_write(tmp_path, yaml.safe_load(ROS_SAMPLE)))
    )
    assert "binning_x" not in (tmp_path / "plain.yaml").read_text()
    assert yaml.safe_load((tmp_path / "plain.yaml").read_text()) == yaml.safe_load(ROS_SAMPLE)


def test_binning_and_region_give_the_published_images_camera(tmp_path):
    cal = load_calibration(_write(tmp_path, ROS_FULL))
    img = cal.image_camera()
    assert (img.width, img.height) == (512, 400)
    intr = cal.intrinsics()
    assert (intr.px, intr.py) == (812.5 / 2, 810.25 / 2)
    assert (intr.u0, intr.v0) == ((641.2 - 64 - 0.5) / 2, (478.9 - 32 - 0.5) / 2)
    # A point of the full sensor and the same point in the binned region: one direction.
    full = Calibration(cal.camera_matrix, cal.distortion, 1280, 960, model="equidistant")
    uv = np.random.default_rng(0).uniform([100, 60], [1050, 800], (50, 2))
    uv_binned = (uv - (64, 32) - 0.5) / 2
    assert np.abs(cal.undistort_points(uv_binned) - full.undistort_points(uv)).max() < 1e-12
    cal.check_frame((400, 512), "binned.png")
    with pytest.raises(InputError, match="calibrated size 512x400, got 1280x960"):
        cal.check_frame((960, 1280), "full.png")
    # Averaging 2x2 blocks moves the centroid of a smooth blob as the binned camera says
    # (ROS's image_geometry, without the (b - 1)/2 term, would be 0.25 px off).
    v, u = np.indices((960, 1280))
    grey = np.exp(-((u - 517.3) ** 2 + (v - 311.8) ** 2) / (2 * 6.0**2))
    region = grey[32 : 32 + 800, 64 : 64 + 1024]
    binned = region.reshape(400, 2, 512, 2).mean(axis=(1, 3))

    def centroid(a):
        v, u = np.indices(a.shape)
        return np.array([(u * a).sum(), (v * a).sum()]) / a.sum()

    expect = (centroid(grey) - (64, 32) - 0.5) / 2
    assert np.abs(centroid(binned) - expect).max() < 1e-9
    assert np.abs(centroid(binned) - (centroid(grey) - (64, 32)) / 2).max() > 0.24


def test_a_rectified_stream_is_the_pinhole_p(tmp_path):
    cal = load_calibration(_write(tmp_path, ROS_FULL), stream="rectified")
    assert not cal.has_distortion
    intr = cal.intrinsics()
    assert (intr.px, intr.u0, intr.v0) == (350.0, (630.5 - 64 - 0.5) / 2, (470.5 - 32 - 0.5) / 2)
    assert np.array_equal(
        cal.undistort_points([[intr.u0 + 35.0, intr.v0]]), [[0.1, 0.0]]
    )  # no lens
    raw = cal.with_stream("raw")
    assert raw.has_distortion and raw.intrinsics().px == 812.5 / 2


def test_equidistant_undistortion_inverts_opencv_fisheye():
    import cv2

    K = np.array([[380.0, 0, 321.3], [0, 381.0, 238.6], [0, 0, 1]])
    d = np.array([0.05, -0.02, 0.004, -0.001])
    cal = Calibration(K, d, 640, 480, model="equidistant")
    rng = np.random.default_rng(3)
    xy = rng.uniform([-1.2, -0.9], [1.2, 0.9], (400, 2))  # about 100 degrees across
    uv, _ = cv2.fisheye.projectPoints(np.c_[xy, np.ones(len(xy))].reshape(-1, 1, 3),
                                      np.zeros(3), np.zeros(3), K, d)  # fmt: skip
    assert np.abs(cal.undistort_points(uv.reshape(-1, 2)) - xy).max() * 380 < 1e-6  # [px]
    assert np.allclose(cal.distort_points(xy), uv.reshape(-1, 2), atol=1e-9)
    # The radial-tangential model on the same numbers is another lens.
    other = Calibration(K, [*d, 0.0], 640, 480)
    assert np.abs(other.undistort_points(uv.reshape(-1, 2)) - xy).max() * 380 > 1.0
    # A frame remapped to the pinhole: a dot drawn where the fisheye sees it lands at K xy.
    frame = np.full((480, 640), 255, np.uint8)
    u, v = cal.distort_points([[0.6, -0.4]])[0]
    cv2.circle(frame, (round(u * 16), round(v * 16)), 5 * 16, 0, -1, cv2.LINE_AA, 4)
    flat = 255.0 - cal.undistort_image(frame).astype(float)
    vv, uu = np.indices(flat.shape)
    c = np.array([(uu * flat).sum(), (vv * flat).sum()]) / flat.sum()
    assert np.abs(c - cal.intrinsics().to_pixels([[0.6, -0.4]])[0]).max() < 0.5


def test_camera_info_messages_read_like_files(tmp_path):
    from types import SimpleNamespace

    from legvs.camera.calibration import camera_info, from_camera_info

    cal = load_calibration(_write(tmp_path, ROS_FULL))
    info = camera_info(cal)
    msg = SimpleNamespace(**{**info, "roi": SimpleNamespace(**info["roi"])})
    back = from_camera_info(msg, "bag:/camera_info")
    for key in ("camera_matrix", "distortion", "rectification", "projection"):
        assert np.array_equal(getattr(back, key), getattr(cal, key))
    assert (back.binning, back.roi, back.model) == (cal.binning, cal.roi, cal.model)
    # a driver's uncalibrated message: K all zeros, refused naming the key
    msg.k = [0.0] * 9
    with pytest.raises(InputError, match=r"^bag:/camera_info: camera_matrix: expected focal"):
        from_camera_info(msg, "bag:/camera_info")
    # no model and no numbers: a pinhole; R and P all zero: none given
    msg = SimpleNamespace(**{**info, "roi": None, "distortion_model": "", "d": [], "r": [0.0] * 9,
                             "p": [0.0] * 12, "binning_x": 0, "binning_y": 0})  # fmt: skip
    plain = from_camera_info(msg)
    assert plain.plain and not plain.has_distortion and plain.intrinsics().px == 812.5
    with pytest.raises(InputError, match="projection_matrix: expected the rectified camera P"):
        from_camera_info(msg, stream="rectified")


def _with(**changes):
    data = yaml.safe_load(yaml.safe_dump(ROS_FULL))
    for key, value in changes.items():
        head, _, tail = key.partition("__")
        if tail:
            data[head][tail] = value
        else:
            data[head] = value
    return data


@pytest.mark.parametrize(
    ("changes", "key", "words"),
    [
        ({"binning_x": -1}, "binning_x", "an integer in 0..64"),
        ({"binning_y": 1.5}, "binning_y", "an integer in 0..64"),
        ({"roi__x_offset": 300}, "roi", "inside the 1280x960 image"),
        ({"roi__do_rectify": "yes"}, "roi.do_rectify", "true or false"),
        ({"roi": [1, 2]}, "roi", "a mapping"),
        ({"rectification_matrix__data": [1, 0, 0, 0, 1, 0, 0, 0, 2]}, "rectification_matrix",
         "a rotation"),
        ({"projection_matrix__data": [700, 1, 630, 0, 0, 700, 470, 0, 0, 0, 1, 0]},
         "projection_matrix", "no skew"),
        ({"projection_matrix__data": [700, 0, 630]}, "projection_matrix.data", "12 finite"),
        ({"distortion_coefficients__data": [0.1, 0.2, 0.3, 0.4, 0.5]},
         "distortion_coefficients.data", "0 or 4 finite"),
        ({"camera_name": 3}, "camera_name", "a string"),
    ],
)  # fmt: skip
def test_refused_camera_info_fields_are_named(tmp_path, changes, key, words):
    path = _write(tmp_path, _with(**changes))
    with pytest.raises(InputError) as info:
        load_calibration(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}:") and words in msg and "\n" not in msg


def test_a_rectified_region_to_rectify_is_refused(tmp_path):
    path = _write(tmp_path, _with(roi__do_rectify=True))
    assert load_calibration(path).roi_rectify  # the raw images: accepted
    with pytest.raises(InputError, match=r"roi.do_rectify: expected false for a rectified"):
        load_calibration(path, stream="rectified")


def test_opencv_files_hold_the_images_camera(tmp_path):
    cal = load_calibration(_write(tmp_path, _with(distortion_model="plumb_bob",
                           distortion_coefficients__data=[-0.2, 0.05, 0, 0, 0])))  # fmt: skip
    write_opencv(tmp_path / "cv.yml", cal)
    back = load_calibration(tmp_path / "cv.yml")
    assert back.plain and np.array_equal(back.camera_matrix, cal.image_camera().camera_matrix)
    with pytest.raises(InputError, match=r"distortion_model: .*'equidistant'"):
        write_opencv(tmp_path / "cv.yml", load_calibration(_write(tmp_path, ROS_FULL)))


@pytest.mark.parametrize("name", ["ros.yaml", "cv.yml", "cv.xml"])
def test_a_calibration_written_onto_a_planted_link_replaces_the_link(tmp_path, name):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    path = tmp_path / name
    path.symlink_to(victim)
    cal = Calibration(
        np.array([[500.0, 0, 160], [0, 500.0, 120], [0, 0, 1]]), np.zeros(5), 320, 240
    )
    (write_ros if name.startswith("ros") else write_opencv)(path, cal)
    assert victim.read_text() == "keep" and not path.is_symlink()
    assert load_calibration(path).width == 320
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([name, "victim.txt"])
