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
S = 10**9  # one second in the bags' nanoseconds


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


# ---- bags of the simulator's renders --------------------------------------------------------------
PANDA_JOINTS = [f"panda_joint{j}" for j in range(1, 8)] + ["panda_finger_joint1", "panda_finger_joint2"]


# the soft scene's palm camera; the parallel-jaw scene's two scene cameras (fed-hanet-mv)
SCENES = {"open-palm-tennis-ball": ("palm-kinect",), "pinch-banana": ("front", "side")}


def render_scene(scene: str, cameras: tuple[str, ...]) -> tuple[dict[str, Any], np.ndarray]:
    """The cameras' frames after the giver has settled (0.5 s), each with its pose in the arm's base
    frame, and the arm's joints (a MuJoCo world: the caller is a `sim` test)."""
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import compose
    from handoverkit.sim.world import SimWorld

    world = SimWorld(build_scene(compose(scene)), seed=0)
    q = world.data.qpos[world.arm_qpos].copy()
    for _ in range(int(0.5 / world.dt)):
        world.apply_joint_servo(q)
        world.step()
    robot = SimRobot(world)
    base_inv = robot.base_pose().inverse()
    frames = {}
    for c in cameras:
        frame = world.render(c)[0]
        frames[c] = (frame, base_inv.compose(frame.T_world_camera))
    q = robot.joint_positions_rad()
    world.close()
    return frames, q


def scene_bag(folder: Path, kind: str, frames: dict[str, Any], q: np.ndarray, colour: str = "rgb8",
              depth: str = "16UC1", n: int = 20) -> Path:
    """n periods of 50 ms: every camera (colour, registered depth 1 ms later, info), static tf from the
    base to each optical frame, the arm's joints (and fingers), the wrist wrench and a laser scan."""
    import cv2

    from handoverkit.core.geometry import Pose

    w = BagWriter(kind)
    flange = Pose(position_m=(0.4, 0.0, 0.5), quat_wxyz=(0.0, 1.0, 0.0, 0.0))  # the F/T sensor, facing down
    w.tf("/tf_static", S // 10, [("panda_link0", f"{c}_optical", T) for c, (_, T) in frames.items()]
         + [("panda_link0", "ft_sensor", flange)])
    for k in range(n):
        t = S + k * S // 20
        for c, (f, _) in frames.items():
            opt = f"{c}_optical"
            if colour == "jpeg":
                data = cv2.imencode(".jpg", f.rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])[1].tobytes()
                w.compressed(f"/{c}/color/image_raw/compressed", t, data, "rgb8; jpeg compressed bgr8", frame_id=opt)
            elif colour == "png":
                w.compressed(f"/{c}/color/image_raw/compressed", t, cv2.imencode(".png", f.rgb[..., ::-1])[1].tobytes(),
                             "png", frame_id=opt)
            else:
                w.image(f"/{c}/color/image_raw", t, f.rgb if colour == "rgb8" else f.rgb[..., ::-1], colour, frame_id=opt)
            d = np.where(f.depth_m > 0, f.depth_m, np.nan).astype(np.float32)  # 32FC1 drivers write NaN for no reading
            if depth == "16UC1":
                w.image(f"/{c}/depth/image_raw", t + S // 1000, np.round(f.depth_m * 1000).astype(np.uint16), "16UC1",
                        frame_id=opt)
            elif depth == "32FC1":
                w.image(f"/{c}/depth/image_raw", t + S // 1000, d, "32FC1", frame_id=opt)
            else:
                png = cv2.imencode(".png", np.round(f.depth_m * 1000).astype(np.uint16))[1].tobytes()
                w.compressed(f"/{c}/depth/image_raw/compressedDepth", t + S // 1000, b"\0" * 12 + png,
                             "16UC1; compressedDepth png", frame_id=opt)
            w.camera_info(f"/{c}/color/camera_info", t, f.intrinsics, frame_id=opt)
        w.joint_state("/joint_states", t + 2 * S // 1000, PANDA_JOINTS, np.concatenate([q, [0.04, 0.04]]))
        w.wrench("/ft", t + 3 * S // 1000, (0.2, -0.1, 1.5 + 0.01 * k), frame_id="ft_sensor")
        w.laser("/scan", t, np.full(181, 3.0))
    return w.write(folder / (f"{kind}.bag" if kind == "ros1" else kind))


def scene_topics(frames: dict[str, Any], colour: str = "rgb8", depth: str = "16UC1", **kw: Any) -> Any:
    from handoverkit.sensors.bag_stream import BagCamera, BagTopics

    cs = "/color/image_raw/compressed" if colour in ("jpeg", "png") else "/color/image_raw"
    ds = "/depth/image_raw/compressedDepth" if depth == "png" else "/depth/image_raw"
    return BagTopics(cameras=tuple(BagCamera(name=c, topic=f"/{c}{cs}", depth_topic=f"/{c}{ds}") for c in frames),
                     joint_states="/joint_states", joint_names=tuple(PANDA_JOINTS[:7]), wrench="/ft", laser="/scan",
                     tf=True, base_frame="panda_link0", **kw)
