"""The live bridge over Zenoh: message bytes against rosbags, a loopback on 127.0.0.1."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from bagdata import CALIBRATION, STAMP0_NS, H, W, frames, scenario

zenoh = pytest.importorskip("zenoh")

from legvs.real import bridge as zb  # noqa: E402
from legvs.real.rosbag import camera_info_message  # noqa: E402
from legvs.real.servo import Servo  # noqa: E402


def _store():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def test_key_expressions_and_bytes_are_rmw_zenohs():
    store = _store()
    # rmw_zenoh's documented example: /chatter carrying std_msgs/msg/String in domain 0
    assert zb.key_expr(store, 0, "/chatter", "std_msgs/msg/String") == (
        "0/chatter/std_msgs::msg::dds_::String_/"
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    )
    data = zb.twist_bytes(store, 12_345_678_901, "cam", np.arange(6) * 0.1)
    msg = store.deserialize_cdr(data, "geometry_msgs/msg/TwistStamped")
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345_678_901)
    assert [msg.twist.linear.x, msg.twist.angular.z] == [0.0, 0.5]
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation
    assert (
        zb.attachment(3, 7, b"g" * 16)
        == (3).to_bytes(8, "little") + (7).to_bytes(8, "little") + b"g" * 16
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Robot:
    """The robot's side, on its own Zenoh session: publishes frames, collects twists."""

    def __init__(self, port: int) -> None:
        conf = zenoh.Config()
        conf.insert_json5("mode", '"peer"')
        conf.insert_json5("listen/endpoints", f'["tcp/127.0.0.1:{port}"]')
        conf.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(conf)
        self.store = _store()
        key = lambda topic, t: zb.key_expr(self.store, 0, topic, t)  # noqa: E731
        self.image = self.session.declare_publisher(
            key("/camera/image_raw", "sensor_msgs/msg/Image")
        )
        self.info = self.session.declare_publisher(
            key("/camera/camera_info", "sensor_msgs/msg/CameraInfo")
        )
        self.twists: list[tuple[bytes, bytes]] = []
        self.cv = threading.Condition()
        self.sub = self.session.declare_subscriber(
            key("/legvs/twist", "geometry_msgs/msg/TwistStamped"), self._on_twist
        )

    def _on_twist(self, sample) -> None:
        with self.cv:
            self.twists.append(
                (bytes(sample.payload.to_bytes()), bytes(sample.attachment.to_bytes()))
            )
            self.cv.notify_all()

    def send(self, k: int, rgb: np.ndarray) -> None:
        t = self.store.types
        stamp = STAMP0_NS + k
        header = t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp // 10**9, nanosec=stamp % 10**9),
            frame_id="cam_optical_frame",
        )
        info = camera_info_message(t, CALIBRATION, header)
        self.info.put(bytes(self.store.serialize_cdr(info, "sensor_msgs/msg/CameraInfo")))
        img = t["sensor_msgs/msg/Image"](header, H, W, "rgb8", 0, 3 * W, rgb.reshape(-1))
        self.image.put(bytes(self.store.serialize_cdr(img, "sensor_msgs/msg/Image")))

    def wait(self, n: int, timeout: float = 10.0) -> None:
        with self.cv:
            assert self.cv.wait_for(lambda: len(self.twists) >= n, timeout), len(self.twists)


def test_a_loopback_through_zenoh_servos_and_stops(tmp_path):
    from legvs.camera.calibration import from_camera_info

    port = _free_port()
    robot = _Robot(port)
    images = [*frames(), np.full((H, W, 3), 255, np.uint8)]  # the last: target lost
    reference = Servo.from_scenario(scenario(tmp_path), CALIBRATION)
    expected = [reference.step(rgb) for rgb in images]
    config = zb.BridgeConfig(connect=(f"tcp/127.0.0.1:{port}",), frame_timeout=5.0)
    try:
        with zb.ZenohBridge(config) as bridge:
            time.sleep(0.3)  # the two sessions meet
            robot.send(0, images[0])
            msg = bridge.wait_calibration(5.0)
            assert msg is not None
            servo = Servo.from_scenario(scenario(tmp_path), from_camera_info(msg, "camera_info"))
            for k, rgb in enumerate(images):
                if k:
                    robot.send(k, rgb)
                got = next(zb.serve(bridge, servo, limit=1))
                assert got[0] == 0 and np.array_equal(got[1], expected[k])
                robot.wait(2 * (k + 1))  # the twist, then serve's closing zero
        robot.wait(2 * len(images) + 1)  # close: one more zero twist
    finally:
        robot.session.close()
    store = robot.store
    sent = [robot.twists[2 * k][0] for k in range(len(images))]
    for k, data in enumerate(sent):  # the bytes rosbags serializes for the same twist
        assert data == zb.twist_bytes(store, STAMP0_NS + k, "cam_optical_frame", expected[k])
    last = store.deserialize_cdr(sent[-1], "geometry_msgs/msg/TwistStamped").twist
    assert [last.linear.x, last.linear.z, last.angular.z] == [0.0, 0.0, 0.0]  # target lost
    for data, _ in robot.twists[1::2] + robot.twists[-1:]:
        t = store.deserialize_cdr(data, "geometry_msgs/msg/TwistStamped").twist
        assert [t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z] == [
            0.0
        ] * 6
    seqs = [int.from_bytes(att[:8], "little") for _, att in robot.twists]
    assert seqs == list(range(1, len(robot.twists) + 1))


def test_no_frames_means_a_zero_twist(tmp_path):
    port = _free_port()
    robot = _Robot(port)
    try:
        config = zb.BridgeConfig(connect=(f"tcp/127.0.0.1:{port}",), frame_timeout=0.2)
        servo = Servo.from_scenario(scenario(tmp_path), CALIBRATION)
        with zb.ZenohBridge(config) as bridge:
            time.sleep(0.3)
            k, v, status = next(zb.serve(bridge, servo))
            assert (k, status) == (-1, "no_frames") and not v.any()
            robot.wait(1)
    finally:
        robot.session.close()


def test_legvs_bridge_servos_a_robot_and_ends_on_a_zero_twist(tmp_path, capsys):
    from legvs.cli import main as cli

    port = _free_port()
    robot = _Robot(port)
    stop = threading.Event()
    image = frames()[0]

    def camera() -> None:  # a camera driver publishing at 20 Hz
        k = 0
        while not stop.is_set():
            robot.send(k, image)
            k += 1
            time.sleep(0.05)

    driver = threading.Thread(target=camera, daemon=True)
    driver.start()
    try:
        argv = ["bridge", "--target", str(scenario(tmp_path)), "--connect", f"tcp/127.0.0.1:{port}"]
        rc = cli.main([*argv, "--frames", "3", "--quiet", "--bag", str(tmp_path / "bag")])
        out, err = capsys.readouterr()
    finally:
        stop.set()
        driver.join()
        time.sleep(0.2)
        robot.session.close()
    assert rc == 1 and "(5 twists sent)" in out, err  # 3 twists, serve's zero, close's zero
    store = robot.store
    twists = [
        store.deserialize_cdr(d, "geometry_msgs/msg/TwistStamped").twist for d, _ in robot.twists
    ]
    speeds = [abs(t.linear.x) + abs(t.angular.z) for t in twists]
    assert len(twists) == 5 and all(s > 0 for s in speeds[:3]) and speeds[3:] == [0.0, 0.0]
    assert (tmp_path / "bag" / "metadata.yaml").is_file()
