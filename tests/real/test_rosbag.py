"""ROS 2 bags in (frames and CameraInfo) and out (twists, features, status), no ROS installed."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from bagdata import CALIBRATION, PERIOD_NS, STAMP0_NS, H, W, frames, scenario, write_bag

from legvs.camera.calibration import write_ros
from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.real import rosbag


def detect(capsys, *argv) -> list[dict]:
    rc = cli.main(["detect", *map(str, argv), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    return [json.loads(line) for line in out.splitlines()]


@pytest.fixture(scope="module")
def images():
    return frames()


@pytest.mark.parametrize(
    ("encoding", "storage"),
    [("rgb8", "mcap"), ("bgr8", "sqlite3"), ("rgba8", "mcap"), ("png", "sqlite3"),
     ("jpeg", "mcap"), ("mono8", "mcap")],
)  # fmt: skip
def test_a_bag_measures_as_the_same_frames_as_image_files(
    tmp_path, capsys, images, encoding, storage
):
    sc = scenario(tmp_path)
    bag = write_bag(tmp_path / "bag", images, encoding, storage)
    files = []
    for k, rgb in enumerate(images):  # the same pixels as files a user would have
        ext = {"jpeg": "jpg"}.get(encoding, "png")
        files.append(tmp_path / f"f{k}.{ext}")
        pixels = rgb[..., 1] if encoding == "mono8" else rgb[..., ::-1]
        if encoding == "jpeg":  # the very bytes in the bag
            _ok, data = cv2.imencode(".jpg", rgb[..., ::-1])
            files[-1].write_bytes(data.tobytes())
        else:
            cv2.imwrite(str(files[-1]), pixels)
    write_ros(tmp_path / "cam.yaml", CALIBRATION)
    from_files = detect(capsys, *files, "--target", sc, "--calibration", tmp_path / "cam.yaml")
    from_bag = detect(capsys, bag, "--target", sc)  # its CameraInfo
    assert [r["status"] for r in from_bag] == ["ok"] * 3
    assert from_bag == from_files  # bit for bit: JSON floats print every digit
    single = bag / next(p.name for p in bag.iterdir() if p.suffix in (".mcap", ".db3"))
    assert detect(capsys, single, "--target", sc) == from_files  # the storage file alone


def test_bag_frames_carry_stamps_and_frame_ids(tmp_path, images):
    bag = write_bag(tmp_path / "bag", images)
    got = list(rosbag.bag_frames(bag))
    assert [f.stamp_ns for f in got] == [STAMP0_NS + k * PERIOD_NS for k in range(3)]
    assert [f.log_time_ns - f.stamp_ns for f in got] == [2_000_000] * 3
    assert {f.frame_id for f in got} == {"cam_optical_frame"}
    assert all(np.array_equal(f.image, rgb) for f, rgb in zip(got, images, strict=True))
    assert len(list(rosbag.bag_frames(bag, limit=2))) == 2
    cal = rosbag.bag_calibration(bag)
    assert np.array_equal(cal.camera_matrix, CALIBRATION.camera_matrix)
    assert np.array_equal(cal.distortion, CALIBRATION.distortion)  # (a message has no name)


class _Msg:
    def __init__(self, encoding, pixels, step=None, big=False):
        self.encoding, self.is_bigendian = encoding, int(big)
        self.height, self.width = pixels.shape[:2]
        row = pixels.reshape(self.height, -1).view(np.uint8)
        self.step = step or row.shape[1]
        pad = np.zeros((self.height, self.step - row.shape[1]), np.uint8)
        self.data = np.hstack([row, pad]).reshape(-1)


def test_raw_encodings_decode_to_rgb_or_grey():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (6, 8, 3), dtype=np.uint8)
    assert np.array_equal(rosbag.decode_image(_Msg("rgb8", rgb, step=32)), rgb)  # padded rows
    assert np.array_equal(rosbag.decode_image(_Msg("bgr8", rgb[..., ::-1].copy())), rgb)
    grey16 = rng.integers(0, 65536, (6, 8), dtype=np.uint16)
    for big in (False, True):
        raw = grey16.astype(">u2" if big else "<u2")
        out = rosbag.decode_image(_Msg("mono16", raw, big=big))
        assert out.dtype == np.uint16 and np.array_equal(out, grey16)
    # UYVY of a flat colour (OpenCV's encoder): the colour back
    uyvy = cv2.cvtColor(np.full((6, 8, 3), (200, 120, 40), np.uint8), cv2.COLOR_RGB2YUV_UYVY)
    out = rosbag.decode_image(_Msg("uyvy", uyvy.reshape(6, 8, 2)))
    assert out.shape == (6, 8, 3) and np.abs(out.astype(int) - (200, 120, 40)).max() <= 3
    # a Bayer mosaic of a flat colour (RGGB: R at even rows and columns) demosaics to it
    mosaic = np.empty((8, 8), np.uint8)
    mosaic[0::2, 0::2], mosaic[1::2, 1::2] = 200, 40
    mosaic[0::2, 1::2] = mosaic[1::2, 0::2] = 120
    out = rosbag.decode_image(_Msg("bayer_rggb8", mosaic))
    assert np.array_equal(out[2:-2, 2:-2], np.broadcast_to((200, 120, 40), (4, 4, 3)))


@pytest.mark.parametrize(
    ("msg", "words"),
    [
        (_Msg("32FC1", np.zeros((4, 4), np.float32)), "encoding: expected one of"),
        (_Msg("rgb8", np.zeros((4, 4), np.uint8)), "data: expected 4 rows of step >= 12"),
    ],
)
def test_bad_images_are_named_input_errors(msg, words):
    with pytest.raises(InputError, match=rf"^bag:/cam#0: {words}"):
        rosbag.decode_image(msg, "bag:/cam#0")


def test_topics_are_chosen_or_named(tmp_path, images):
    bag = write_bag(tmp_path / "bag", images[:1], topic="/cam/image_rect")
    assert rosbag.stream_of("/cam/image_rect_color/compressed") == "rectified"
    assert rosbag.bag_calibration(bag).stream == "rectified"  # an image_rect topic: P
    with pytest.raises(InputError, match=r"--image-topic: expected one of the bag's image "):
        list(rosbag.bag_frames(bag, "/cam/image_raw"))
    with pytest.raises(InputError, match=r"expected a rosbag2 \(a folder with metadata.yaml"):
        list(rosbag.bag_frames(tmp_path))
    none = write_bag(tmp_path / "nocal", images[:1], calibration=None)
    assert rosbag.bag_calibration(none) is None


def test_a_replay_writes_the_servos_twists_to_a_bag_others_read(tmp_path, capsys, images):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = write_bag(tmp_path / "bag", images)
    out = tmp_path / "twists"
    rc = cli.main(
        ["replay", str(bag), "--target", str(scenario(tmp_path)), "--bag", str(out),
         "--out", str(tmp_path / "run"), "--quiet"]
    )  # fmt: skip
    text, err = capsys.readouterr()
    assert rc == 1 and "replay:" not in err and "bag        " in text  # frames ended first
    record = np.load(tmp_path / "run" / "trajectory.npz")
    msgs = {}
    with next(out.glob("*.mcap")).open("rb") as fh:  # the mcap project's own reader
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append(msg)
    twists = msgs[rosbag.TWIST_TOPIC]
    assert [m.header.frame_id for m in twists] == ["cam_optical_frame"] * 3
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in twists]
    assert stamps == [STAMP0_NS + k * PERIOD_NS for k in range(3)]  # the frames' own stamps
    v = np.array([[*_xyz(m.twist.linear), *_xyz(m.twist.angular)] for m in twists])
    assert np.array_equal(v, record["v_c"]) and np.abs(v).max() > 0
    errors = np.array([m.data for m in msgs[rosbag.ERROR_TOPIC]])
    assert np.array_equal(errors, record["error"])
    names = msgs[rosbag.FEATURES_TOPIC][0].layout.dim[0].label.split(",")
    assert len(names) == errors.shape[1]
    status = msgs[rosbag.STATUS_TOPIC][-1].status[0]
    assert status.level == 0 and status.values[0].value == "running"


def _xyz(v) -> list[float]:
    return [v.x, v.y, v.z]


def test_servo_writes_a_lost_target_as_a_zero_twist(tmp_path, images):
    from rosbags.highlevel import AnyReader

    from legvs.real.servo import Servo

    servo = Servo.from_scenario(scenario(tmp_path), CALIBRATION)
    with rosbag.BagRecorder(tmp_path / "out", "cam", storage="sqlite3") as rec:
        servo.attach(rec)
        servo.step(images[0], stamp_ns=5)
        servo.step(np.full((H, W, 3), 255, np.uint8), stamp_ns=7)  # no target
    with AnyReader([tmp_path / "out"]) as reader:
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
    twists = [(t, m) for topic, t, m in got if topic == rosbag.TWIST_TOPIC]
    assert [t for t, _ in twists] == [5, 7]
    last = twists[-1][1].twist
    assert [last.linear.x, last.linear.y, last.angular.z] == [0.0, 0.0, 0.0]
    assert [topic for topic, t, _ in got if t == 7] == [rosbag.TWIST_TOPIC, rosbag.STATUS_TOPIC]
    diag = [m for topic, t, m in got if topic == rosbag.STATUS_TOPIC][-1].status[0]
    assert diag.level == 1 and diag.message.startswith("target_lost")
    with pytest.raises(InputError, match="expected a new bag folder"):
        rosbag.BagRecorder(tmp_path / "out")


def test_a_runs_bag_holds_its_twists_at_the_frames_times(tmp_path, capsys):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = tmp_path / "bag"
    sc = str(Path(__file__).parents[2] / "scenarios" / "sim_quad.yaml")
    argv = ["run", sc, "--out", str(tmp_path / "run"), "--bag", str(out)]
    rc = cli.main([*argv, "--set", "control.max_iterations=40", "--quiet"])
    assert rc in (0, 1), capsys.readouterr().err
    record = np.load(tmp_path / "run" / "trajectory.npz")
    with next(out.glob("*.mcap")).open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        got = [(c.topic, m) for _, c, _, m in reader.iter_decoded_messages()]
    twists = [m for topic, m in got if topic == rosbag.TWIST_TOPIC]
    v = np.array([[*_xyz(m.twist.linear), *_xyz(m.twist.angular)] for m in twists])
    assert np.array_equal(v, record["v_c"])
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in twists])
    assert np.abs(stamps - record["t"]).max() < 1e-9
    assert not [topic for topic, _ in got if topic == rosbag.IMAGE_TOPIC]  # nothing rendered
