"""Small ROS bags written with rosbags' writers, for the bag tests (ROS 2 .db3 and .mcap, ROS 1 .bag).

`BagWriter(kind)` collects messages built from plain arrays (images, depth, camera info, joint
states, wrench, tf, laser scans) with the message classes of that ROS version, and `write(path)`
stores them. Times are nanoseconds of the bag's clock; header stamps are set to the same time.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

KINDS = ("db3", "mcap", "ros1")


def _store(kind: str) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if kind != "ros1":
        return get_typestore(Stores.ROS2_HUMBLE)
    store = get_typestore(Stores.ROS1_NOETIC)
    # Noetic's store lacks tf2_msgs; its definition is one line
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    return store


class BagWriter:
    def __init__(self, kind: str) -> None:
        assert kind in KINDS, kind
        self.kind, self.store = kind, _store(kind)
        self.messages: list[tuple[str, str, int, Any]] = []  # topic, type, time (ns), message

    @property
    def T(self) -> dict[str, Any]:
        return self.store.types

    def header(self, t_ns: int, frame_id: str) -> Any:
        stamp = self.T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        extra = {"seq": 0} if self.kind == "ros1" else {}
        return self.T["std_msgs/msg/Header"](**extra, stamp=stamp, frame_id=frame_id)

    def add(self, topic: str, msgtype: str, t_ns: int, msg: Any) -> None:
        self.messages.append((topic, msgtype, t_ns, msg))

    # ---- messages from arrays -------------------------------------------------------------------
    def image(self, topic: str, t_ns: int, pixels: np.ndarray, encoding: str, frame_id: str = "camera_optical",
              *, pad: int = 0, bigendian: bool = False) -> None:
        """An Image; `pad` bytes at the end of every row (step > width * bytes per pixel)."""
        a = np.ascontiguousarray(pixels)
        if bigendian:
            a = a.astype(a.dtype.newbyteorder(">"))
        h, w = a.shape[:2]
        rows = a.view(np.uint8).reshape(h, -1)
        if pad:
            rows = np.concatenate([rows, np.zeros((h, pad), np.uint8)], axis=1)
        msg = self.T["sensor_msgs/msg/Image"](header=self.header(t_ns, frame_id), height=h, width=w, encoding=encoding,
                                              is_bigendian=int(bigendian), step=rows.shape[1],
                                              data=np.ascontiguousarray(rows).ravel())
        self.add(topic, "sensor_msgs/msg/Image", t_ns, msg)

    def compressed(self, topic: str, t_ns: int, data: bytes, fmt: str, frame_id: str = "camera_optical") -> None:
        msg = self.T["sensor_msgs/msg/CompressedImage"](header=self.header(t_ns, frame_id), format=fmt,
                                                        data=np.frombuffer(data, dtype=np.uint8).copy())
        self.add(topic, "sensor_msgs/msg/CompressedImage", t_ns, msg)

    def camera_info(self, topic: str, t_ns: int, intrinsics: Any, frame_id: str = "camera_optical") -> None:
        k = intrinsics
        K = np.array([k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1], dtype=float)
        P = np.array([k.fx_px, 0, k.cx_px, 0, 0, k.fy_px, k.cy_px, 0, 0, 0, 1, 0], dtype=float)
        names = ("D", "K", "R", "P") if self.kind == "ros1" else ("d", "k", "r", "p")
        arrays = dict(zip(names, (np.zeros(5), K, np.eye(3).ravel(), P), strict=True))
        roi = self.T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        msg = self.T["sensor_msgs/msg/CameraInfo"](header=self.header(t_ns, frame_id), height=k.height_px,
                                                   width=k.width_px, distortion_model="plumb_bob", **arrays,
                                                   binning_x=0, binning_y=0, roi=roi)
        self.add(topic, "sensor_msgs/msg/CameraInfo", t_ns, msg)

    def joint_state(self, topic: str, t_ns: int, names: list[str], q: np.ndarray) -> None:
        msg = self.T["sensor_msgs/msg/JointState"](header=self.header(t_ns, ""), name=list(names),
                                                   position=np.asarray(q, float), velocity=np.zeros(0),
                                                   effort=np.zeros(0))
        self.add(topic, "sensor_msgs/msg/JointState", t_ns, msg)

    def wrench(self, topic: str, t_ns: int, force: Any, torque: Any = (0.0, 0.0, 0.0), frame_id: str = "ft") -> None:
        V = self.T["geometry_msgs/msg/Vector3"]
        w = self.T["geometry_msgs/msg/Wrench"](force=V(x=float(force[0]), y=float(force[1]), z=float(force[2])),
                                               torque=V(x=float(torque[0]), y=float(torque[1]), z=float(torque[2])))
        self.add(topic, "geometry_msgs/msg/WrenchStamped", t_ns,
                 self.T["geometry_msgs/msg/WrenchStamped"](header=self.header(t_ns, frame_id), wrench=w))

    def tf(self, topic: str, t_ns: int, edges: list[tuple[str, str, Any]]) -> None:
        """(parent, child, Pose T_parent_child) edges in one TFMessage."""
        T = self.T
        out = []
        for parent, child, pose in edges:
            p, (w, x, y, z) = pose.position_m, pose.quat_wxyz
            tr = T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                                                  rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))
            out.append(T["geometry_msgs/msg/TransformStamped"](header=self.header(t_ns, parent), child_frame_id=child,
                                                               transform=tr))
        self.add(topic, "tf2_msgs/msg/TFMessage", t_ns, T["tf2_msgs/msg/TFMessage"](transforms=out))

    def laser(self, topic: str, t_ns: int, ranges: np.ndarray, frame_id: str = "laser") -> None:
        n = len(ranges)
        msg = self.T["sensor_msgs/msg/LaserScan"](
            header=self.header(t_ns, frame_id), angle_min=-np.pi / 2, angle_max=np.pi / 2, angle_increment=np.pi / (n - 1),
            time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=10.0,
            ranges=np.asarray(ranges, np.float32), intensities=np.zeros(0, np.float32))
        self.add(topic, "sensor_msgs/msg/LaserScan", t_ns, msg)

    # ---- writing ------------------------------------------------------------------------------------
    def write(self, path: Path) -> Path:
        msgs = sorted(self.messages, key=lambda m: m[2])
        order = list(dict.fromkeys((topic, msgtype) for topic, msgtype, _, _ in msgs))
        if self.kind == "ros1":
            from rosbags.rosbag1 import Writer as Writer1

            with Writer1(path) as w1:
                cons = {key: w1.add_connection(key[0], key[1], typestore=self.store) for key in order}
                for topic, msgtype, t_ns, msg in msgs:
                    w1.write(cons[(topic, msgtype)], t_ns, self.store.serialize_ros1(msg, msgtype))
            return path
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if self.kind == "mcap" else StoragePlugin.SQLITE3
        with Writer(path, version=8, storage_plugin=plugin) as w2:
            cons = {key: w2.add_connection(key[0], key[1], typestore=self.store) for key in order}
            for topic, msgtype, t_ns, msg in msgs:
                w2.write(cons[(topic, msgtype)], t_ns, self.store.serialize_cdr(msg, msgtype))
        return path
