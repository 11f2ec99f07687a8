"""`handoverkit receiver` and `handoverkit evaluate receiver` on a small ROS 1 bag written here."""
import json
import math

import numpy as np
import pytest

from handoverkit.cli.main import main

ANGLES = np.radians(np.arange(-135, 135, 0.35))


def _ranges(circles, wall_x=3.0, seed=0):
    d = np.stack([np.cos(ANGLES), np.sin(ANGLES)], axis=1)
    r = np.where(np.cos(ANGLES) > 0.05, wall_x / np.cos(ANGLES), 0.0)  # 0: no return, as ROS drivers write it
    for c, rad in circles:
        c = np.asarray(c, float)
        b = d @ c
        disc = b ** 2 - (c @ c - rad ** 2)
        hit = (disc >= 0) & (b > 0)
        r = np.where(hit & ((r == 0) | (b - np.sqrt(np.clip(disc, 0, None)) < r)), b - np.sqrt(np.clip(disc, 0, None)), r)
    noise = np.random.default_rng(seed).normal(0, 0.01, len(r))
    return np.where(r > 0, r + noise, 0.0)


def write_bag(path, n=6):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    with Writer(path) as w:
        cs = w.add_connection("/training_scan", "sensor_msgs/msg/LaserScan", typestore=store)
        cl = w.add_connection("/leg_cluster_positions", "geometry_msgs/msg/PoseArray", typestore=store)
        for k in range(n):
            x = 1.0 + 0.1 * k
            legs = [(x, 0.1), (x, -0.1)]
            header = T["std_msgs/msg/Header"](seq=k, stamp=T["builtin_interfaces/msg/Time"](sec=10, nanosec=10 ** 8 * k),
                                              frame_id="laser")
            scan = T["sensor_msgs/msg/LaserScan"](
                header=header, angle_min=float(ANGLES[0]), angle_max=float(ANGLES[-1]),
                angle_increment=math.radians(0.35), time_increment=0.0, scan_time=0.1, range_min=0.03, range_max=11.0,
                ranges=_ranges([(c, 0.06) for c in legs], seed=k).astype(np.float32),
                intensities=np.zeros(0, np.float32))
            poses = [T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=px - 0.04, y=py, z=0.0),
                                                 orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
                     for px, py in legs]
            w.write(cs, 10 ** 8 * (k + 1), store.serialize_ros1(scan, "sensor_msgs/msg/LaserScan"))
            w.write(cl, 10 ** 8 * (k + 1) + 1, store.serialize_ros1(T["geometry_msgs/msg/PoseArray"](header=header, poses=poses),
                                                                    "geometry_msgs/msg/PoseArray"))
    return path


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp("bags") / "walk.bag")


def test_receiver_writes_one_line_per_scan_and_pictures(bag, tmp_path, capsys):
    out = tmp_path / "est.jsonl"
    assert main(["receiver", str(bag), "--out", str(out), "--overlay", str(tmp_path / "png")]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["index"] for r in rows] == list(range(6))
    for k, r in enumerate(rows):
        assert r["x_m"] == pytest.approx(1.0 + 0.1 * k, abs=0.06) and abs(r["y_m"]) < 0.05
        assert r["range_m"] == pytest.approx(math.hypot(r["x_m"], r["y_m"]), abs=1e-3)
        assert r["time_s"] == pytest.approx(10 + 0.1 * k)
    assert len(list((tmp_path / "png").glob("walk_*.png"))) == 6
    cap = capsys.readouterr()
    assert "receiver found in 6" in cap.out and "scan 6/6" in cap.err


def test_no_estimate_has_a_reason(bag, tmp_path):
    out = tmp_path / "far.jsonl"
    assert main(["receiver", str(bag), "--out", str(out), "--range-max", "0.6"]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert all(r["x_m"] is None and r["reason"] for r in rows)


def test_evaluate_receiver_prints_the_figures(bag, tmp_path, capsys):
    assert main(["evaluate", "receiver", str(bag), "--pictures", str(tmp_path / "ev"), "--every", "2"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("walk.bag"))
    assert row.split()[1:5] == ["6", "6", "100.0%", "0.0%"]
    assert len(list((tmp_path / "ev").glob("*.png"))) == 3


@pytest.mark.parametrize("argv, message", [
    (["receiver", "{tmp}/missing.bag", "--out", "{tmp}/a.jsonl"], "no such bag"),
    (["receiver", "{bag}", "--out", "{tmp}/a.txt"], "--out must name a .jsonl file"),
    (["receiver", "{bag}", "--out", "{tmp}/a.jsonl", "--scan-topic", "/scan"], "has no topic /scan; its topics:"),
    (["receiver", "{junk}", "--out", "{tmp}/a.jsonl"], "is not a ROS 1 bag"),
    (["evaluate", "receiver", "{bag}", "--labels-topic", "/x"], "no labels topic /x"),
    (["evaluate", "receiver", "{bag}", "--tolerance", "0"], "--tolerance must be positive"),
])
def test_errors_are_one_line(bag, tmp_path, capsys, argv, message):
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"\x00garbage")
    argv = [a.format(tmp=tmp_path, bag=bag, junk=junk) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handoverkit: error: ") and message in err and "\n" not in err
    assert "Traceback" not in err
