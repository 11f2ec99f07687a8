"""ROS 1 and ROS 2 bags written here with rosbags' writers and read back as LaserScans."""
import math
from pathlib import Path

import numpy as np
import pytest

from handoverkit.core.errors import SensorError
from handoverkit.sensors.laser_bag import count_scans, person_from_labels, read_bag_scans, scan_topics

N_BEAMS = 200
INC = math.radians(0.5)


def _msgs(store, k, ranges):
    T = store.types
    stamp = T["builtin_interfaces/msg/Time"](sec=100 + k, nanosec=5)
    ros1 = "seq" in T["std_msgs/msg/Header"].__dataclass_fields__  # ROS 1 headers carry a sequence number
    header = T["std_msgs/msg/Header"](**({"seq": k} if ros1 else {}), stamp=stamp, frame_id="laser")
    scan = T["sensor_msgs/msg/LaserScan"](
        header=header, angle_min=-INC * N_BEAMS / 2, angle_max=INC * (N_BEAMS / 2 - 1), angle_increment=INC,
        time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=10.0,
        ranges=np.asarray(ranges, dtype=np.float32), intensities=np.zeros(0, dtype=np.float32))
    P = T["geometry_msgs/msg/Pose"]
    pose = P(position=T["geometry_msgs/msg/Point"](x=1.0 + 0.1 * k, y=0.0, z=0.0),
             orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    labels = T["geometry_msgs/msg/PoseArray"](header=header, poses=[pose])
    return scan, labels


def _ranges(k):
    r = np.full(N_BEAMS, 3.0)
    r[10], r[11], r[12] = 0.0, np.inf, np.nan  # ROS's ways of saying "no return"
    r[13] = 20.0  # beyond range_max
    r[100 + k] = 1.0
    return r


def write_ros1(path: Path, n: int = 3, labels: bool = True) -> Path:
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer(path) as w:
        cs = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        cl = w.add_connection("/legs", "geometry_msgs/msg/PoseArray", typestore=store) if labels else None
        for k in range(n):
            scan, lab = _msgs(store, k, _ranges(k))
            w.write(cs, 10 ** 9 * (k + 1), store.serialize_ros1(scan, "sensor_msgs/msg/LaserScan"))
            if cl is not None:
                w.write(cl, 10 ** 9 * (k + 1) + 1, store.serialize_ros1(lab, "geometry_msgs/msg/PoseArray"))
    return path


def write_ros2(path: Path, n: int = 3) -> Path:
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(path, version=8) as w:
        cs = w.add_connection("/front/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        for k in range(n):
            scan, _ = _msgs(store, k, _ranges(k))
            w.write(cs, 10 ** 9 * (k + 1), store.serialize_cdr(scan, "sensor_msgs/msg/LaserScan"))
    return path


def test_ros1_bag_round_trip_with_labels(tmp_path):
    bag = write_ros1(tmp_path / "a.bag")
    assert scan_topics(bag) == ["/scan"] and count_scans(bag) == 3
    got = list(read_bag_scans(bag, labels_topic="/legs"))
    assert [g.index for g in got] == [0, 1, 2]
    s = got[1].scan
    assert len(s.ranges_m) == N_BEAMS and s.scanner_name == "laser"
    assert s.timestamp_s == pytest.approx(101 + 5e-9)
    assert np.all(np.isinf(s.ranges_m[10:14]))  # 0, inf, NaN, beyond range_max
    assert s.ranges_m[101] == pytest.approx(1.0)
    assert s.angles_rad[1] - s.angles_rad[0] == pytest.approx(INC)
    np.testing.assert_allclose(got[2].labels_m, [[1.2, 0.0]])


def test_ros2_bag_round_trip(tmp_path):
    bag = write_ros2(tmp_path / "b2")
    got = list(read_bag_scans(bag))
    assert len(got) == 3 and got[0].labels_m is None
    assert got[2].scan.ranges_m[102] == pytest.approx(1.0)
    db3 = next(bag.glob("*.db3"))  # the storage file names its bag too
    assert count_scans(db3, "/front/scan") == 3


def test_errors_are_one_line_and_name_what_is_there(tmp_path):
    bag = write_ros1(tmp_path / "a.bag")
    with pytest.raises(SensorError, match=r"no topic /nope; its topics: /legs \(geometry_msgs/msg/PoseArray\), /scan"):
        list(read_bag_scans(bag, scan_topic="/nope"))
    with pytest.raises(SensorError, match="holds geometry_msgs/msg/PoseArray, not sensor_msgs/LaserScan"):
        list(read_bag_scans(bag, scan_topic="/legs"))
    with pytest.raises(SensorError, match="no labels topic /x"):
        list(read_bag_scans(bag, labels_topic="/x"))
    junk = tmp_path / "junk.bag"
    junk.write_text("not a bag at all")
    with pytest.raises(SensorError, match="is not a ROS 1 bag") as e:
        list(read_bag_scans(junk))
    assert "\n" not in str(e.value)
    with pytest.raises(SensorError, match="no such bag"):
        list(read_bag_scans(tmp_path / "missing.bag"))


def test_bag_without_laser_scans(tmp_path):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    path = tmp_path / "legs_only.bag"
    with Writer(path) as w:
        c = w.add_connection("/legs", "geometry_msgs/msg/PoseArray", typestore=store)
        w.write(c, 1, store.serialize_ros1(_msgs(store, 0, _ranges(0))[1], "geometry_msgs/msg/PoseArray"))
    with pytest.raises(SensorError, match="holds no sensor_msgs/LaserScan topic; its topics: /legs"):
        list(read_bag_scans(path))


def test_person_from_labels():
    assert person_from_labels(np.zeros((0, 2))) is None
    np.testing.assert_allclose(person_from_labels(np.array([[1.0, 0.1], [1.2, -0.1]])), [1.1, 0.0])
    # Legs farther apart than 0.5 m: the nearer leg.
    np.testing.assert_allclose(person_from_labels(np.array([[2.0, 0.0], [1.0, 0.0]])), [1.0, 0.0])
