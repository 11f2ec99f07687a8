"""A robot's ROS 1 / ROS 2 bag read forward in time: at any moment, the nearest earlier message of
each chosen topic, as handoverkit's types (RGB-D frames, joint positions, wrist wrench, tool pose,
laser scans).

Synchronisation: one clock, the time each message was written to the bag (its receive time,
which every topic shares; header stamps may come from other clocks or be zero). `advance_to(t)`
reads the bag up to t; a camera frame then pairs the latest colour image with the latest depth
image and camera info at or before t, and its pose with the latest tf. Nothing is interpolated.
The stream's time is seconds since the bag's first message; it starts where every camera topic
(colour, depth, info) has sent its first message, so that the first read never comes up empty.

Only the latest raw message of each topic is kept (a bag of images may be many gigabytes), and a
message is decoded when it is first read. Camera poses: from tf (`BagTopics.tf`: the image's
frame in `base_frame`), else from a calibration (`BagCamera.T_base_camera`, a robot file's
hand-eye calibration), else the camera's own frame is the world (`notes` says which).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError, SensorError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.bag_file import bag_topics, open_bag, require_topic, stamp_s, topic_listing, topics_of_type
from handoverkit.sensors.laser_bag import LASER_SCAN_TYPE, scan_from_msg
from handoverkit.sensors.ros_images import (
    CAMERA_INFO_TYPE,
    IMAGE_TYPES,
    color_from_msg,
    depth_from_msg,
    intrinsics_from_info,
)
from handoverkit.sensors.ros_tf import TF_TYPES, TransformTree, frame_name

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
_IDENTITY = Pose(position_m=(0.0, 0.0, 0.0))
TF_WAIT_S = 2.0  # how long after the cameras' first images tf may take to connect them
JOINT_CHECK_MESSAGES = 100  # the named joints must be in one of the joint topic's first messages


@dataclass(frozen=True, kw_only=True)
class BagCamera:
    """One RGB-D camera of a bag: its name for the pipeline and its topics."""

    name: str  # the Robot's camera name (a pipeline asks for 'palm-kinect', 'front', 'wrist', ...)
    topic: str  # colour: sensor_msgs/Image or CompressedImage
    info_topic: str | None = None  # sensor_msgs/CameraInfo; None: `camera_info` beside the colour topic
    depth_topic: str | None = None  # registered to the colour image; None: no depth (every pixel 0)
    frame_id: str | None = None  # the optical frame in tf (z forward); None: the colour image's header frame_id
    T_base_camera: Pose | None = None  # a calibration, used when the replay reads no tf


@dataclass(frozen=True, kw_only=True)
class BagTopics:
    """Which topics of a bag the robot's sensors are, and how tf is read."""

    cameras: tuple[BagCamera, ...]
    joint_states: str | None = None  # sensor_msgs/JointState
    joint_names: tuple[str, ...] = ()  # the arm's joints in that message, in order; (): every joint as it comes
    wrench: str | None = None  # geometry_msgs/WrenchStamped at the wrist
    laser: str | None = None  # sensor_msgs/LaserScan
    tf: bool = False  # read /tf and /tf_static for camera, tool, wrench and laser poses
    base_frame: str | None = None  # the world frame in tf; None: the root of the first camera's tree
    tool_frame: str | None = None  # the tool centre point's frame in tf (z along the approach)

    def __post_init__(self) -> None:
        if not self.cameras:
            raise ConfigError("a bag replay needs at least one camera: --camera NAME=/topic")
        names = [c.name for c in self.cameras]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ConfigError(f"camera name {twice[0]!r} is given twice; each camera needs its own name")
        if self.tool_frame and not self.tf:
            raise ConfigError("a tool frame is looked up in tf: give --tf with --tool-frame")


@dataclass(frozen=True)
class _Latest:
    t_ns: int
    msgtype: str
    raw: bytes


def _sibling_info(topic: str) -> str:
    """Where a driver publishes an image topic's camera info: `camera_info` in the same namespace
    (/camera/color/image_raw/compressed -> /camera/color/camera_info)."""
    base = topic.rstrip("/")
    for transport in ("/compressed", "/compressedDepth"):
        if base.endswith(transport):
            base = base[: -len(transport)]
    return base.rsplit("/", 1)[0] + "/camera_info"


class BagStream:
    """See the module docstring. `notes` lists what was inferred (camera info topics, pose sources)."""

    def __init__(self, path: str | Path, topics: BagTopics) -> None:
        self.path, self.topics = Path(path), topics
        self.notes: list[str] = []
        self.reader = open_bag(self.path)
        try:
            self._setup()
        except BaseException:
            self.reader.close()
            raise

    # ---- opening ---------------------------------------------------------------------------------
    def _setup(self) -> None:
        path, t = self.path, self.topics
        have = bag_topics(self.reader)
        self.kinds: dict[str, str] = {}  # topic -> message type, every topic read
        self.cameras: dict[str, BagCamera] = {}
        for cam in t.cameras:
            self.kinds[cam.topic] = require_topic(path, have, cam.topic, IMAGE_TYPES, f"camera {cam.name!r} image")
            info = cam.info_topic or self._find_info(cam, have)
            self.kinds[info] = require_topic(path, have, info, (CAMERA_INFO_TYPE,), f"camera {cam.name!r} camera info")
            if cam.depth_topic:
                self.kinds[cam.depth_topic] = require_topic(path, have, cam.depth_topic, IMAGE_TYPES,
                                                            f"camera {cam.name!r} depth")
            else:
                self.notes.append(f"camera {cam.name}: no depth topic given; its depth reads 0 (no reading) everywhere")
            self.cameras[cam.name] = dataclasses.replace(cam, info_topic=info)
        for topic, types, what in ((t.joint_states, (JOINT_STATE_TYPE,), "joint states"),
                                   (t.wrench, (WRENCH_TYPE,), "wrench"), (t.laser, (LASER_SCAN_TYPE,), "laser scan")):
            if topic:
                self.kinds[topic] = require_topic(path, have, topic, types, what)
        self.tf_topics = topics_of_type(have, TF_TYPES) if t.tf else []
        if t.tf and not self.tf_topics:
            raise SensorError(f"{path} holds no tf2_msgs/TFMessage topic (/tf, /tf_static) to read camera poses from; "
                              f"its topics: {topic_listing(have)} (leave out --tf to use the robot file's calibration)")
        self.tree = TransformTree()
        self.latest: dict[str, _Latest] = {}
        self.counts: dict[str, int] = dict.fromkeys(self.kinds, 0)
        self._joints: dict[str, float] = {}  # every joint's latest finite position (publishers may split them)
        self._joint_order: list[str] = list(t.joint_names)
        if t.joint_states and t.joint_names:
            self._check_joint_names(t.joint_states, t.joint_names)
        wanted = [c for c in self.reader.connections if c.topic in self.kinds or c.topic in self.tf_topics]
        self.start_bag_ns = int(self.reader.start_time)
        self.end_ns = int(self.reader.end_time)
        self._messages: Iterator[tuple[Any, int, bytes]] = self.reader.messages(connections=wanted)
        self._next = next(self._messages, None)
        self.now_ns = self.start_bag_ns
        self._cache: dict[tuple[str, int], Any] = {}
        needed = [tp for c in self.cameras.values() for tp in (c.topic, c.info_topic, c.depth_topic) if tp]
        while any(self.counts[tp] == 0 for tp in needed):
            if self._next is None:
                empty = sorted({tp for tp in needed if self.counts[tp] == 0})
                raise SensorError(f"{path}: topic {empty[0]} holds no message; a camera needs at least one")
            self._take(self._next)
            self.now_ns = max(self.now_ns, self._next[1])
            self._next = next(self._messages, None)
        self.advance_to(self._rel(self.now_ns))  # the messages of that same instant too
        if t.tf:
            self._wait_for_tf()
        self.start_ns = self.now_ns
        self.base_frame = self._base_frame()
        for name in self.cameras:  # every camera decoded once now: a bad encoding is an error before a run
            frame = self.frame(name)
            if t.tf:
                self.notes.append(f"camera {name}: pose from tf, frame {frame.metadata['frame_id']} in {self.base_frame}")
            elif self.cameras[name].T_base_camera is not None:
                self.notes.append(f"camera {name}: pose from the robot file's calibration (T_base_camera)")
            else:
                self.notes.append(f"camera {name}: no tf and no calibration; the camera's own frame is the world frame")

    def _wait_for_tf(self, within_s: float = TF_WAIT_S) -> None:
        """Read on (at most `within_s`) until tf connects every camera's frame to the base frame."""
        deadline = self.now_ns + round(within_s * 1e9)
        while True:
            try:
                base = self._base_frame()
                for cam in self.cameras.values():
                    self.tree.lookup(base, cam.frame_id or self._msg(cam.topic).header.frame_id)
                return
            except SensorError as exc:
                if self._next is None or self._next[1] > deadline:
                    raise SensorError(f"{exc} (within {within_s:g} s of the cameras' first images); name the "
                                      "camera's optical frame with frame=, or the world with --base-frame") from None
                self.advance_to(self._rel(self._next[1]))

    def _check_joint_names(self, topic: str, names: tuple[str, ...], messages: int = JOINT_CHECK_MESSAGES) -> None:
        """Every named joint is in one of the topic's first messages (before the stream is read)."""
        seen: list[str] = []
        cons = [c for c in self.reader.connections if c.topic == topic]
        for k, (con, _, raw) in enumerate(self.reader.messages(connections=cons)):
            seen += [n for n in self.reader.deserialize(raw, con.msgtype).name if n not in seen]
            if all(n in seen for n in names) or k + 1 >= messages:
                break
        missing = [n for n in names if n not in seen]
        if missing:
            raise SensorError(f"{topic}: no joint {missing[0]!r} in its first {messages} messages; its joints: "
                              f"{', '.join(seen) or 'none (unnamed)'}")

    def _find_info(self, cam: BagCamera, have: dict[str, str]) -> str:
        infos = topics_of_type(have, (CAMERA_INFO_TYPE,))
        guess = _sibling_info(cam.topic)
        if guess in infos:
            self.notes.append(f"camera {cam.name}: intrinsics from {guess} (beside {cam.topic})")
            return guess
        if not infos:
            raise SensorError(f"{self.path} holds no sensor_msgs/CameraInfo topic: camera {cam.name!r} ({cam.topic}) "
                              f"needs its intrinsics; its topics: {topic_listing(have)}")
        raise SensorError(f"camera {cam.name!r}: {self.path} has no {guess} beside {cam.topic}; give its camera info "
                          f"with info=TOPIC (CameraInfo topics there: {', '.join(infos)})")

    def _base_frame(self) -> str:
        if not self.topics.tf:
            return "world"
        if self.topics.base_frame:
            return frame_name(self.topics.base_frame)
        first = next(iter(self.cameras.values()))
        return self.tree.root(first.frame_id or self._msg(first.topic).header.frame_id)

    # ---- reading forward -------------------------------------------------------------------------
    def _take(self, item: tuple[Any, int, bytes]) -> None:
        con, t_ns, raw = item
        if con.topic in self.tf_topics:
            try:
                self.tree.add_message(self.reader.deserialize(raw, con.msgtype))
            except Exception as exc:  # a damaged message: rosbags' own errors
                raise SensorError(f"{self.path}: a {con.topic} message at {self._rel(t_ns):.3f} s does not decode "
                                  f"({' '.join(str(exc).split())})") from None
            return
        self.counts[con.topic] += 1
        if con.topic == self.topics.joint_states:
            self._merge_joints(self.reader.deserialize(raw, con.msgtype))
        elif con.topic == self.topics.wrench and not self._finite_wrench(self.reader.deserialize(raw, con.msgtype)):
            return  # a sensor glitch (NaN): the last good reading stays
        self.latest[con.topic] = _Latest(t_ns, con.msgtype, bytes(raw))

    def _merge_joints(self, msg: Any) -> None:
        """A JointState into the latest position per joint: an arm and its gripper often publish
        separate messages on one topic; a NaN position (a joint not reporting) keeps the last one."""
        pos = np.asarray(msg.position, dtype=float)
        names = list(msg.name) or [f"#{i}" for i in range(len(pos))]  # unnamed: by index
        if not self._joint_order:
            self._joint_order = names[: len(pos)]  # every joint of the first message, in its order
        for name, value in zip(names, pos, strict=False):
            if np.isfinite(value):
                self._joints[name] = float(value)

    @staticmethod
    def _finite_wrench(msg: Any) -> bool:
        f, tq = msg.wrench.force, msg.wrench.torque
        return bool(np.isfinite([f.x, f.y, f.z, tq.x, tq.y, tq.z]).all())

    def _rel(self, t_ns: int) -> float:
        return (t_ns - self.start_bag_ns) * 1e-9

    @property
    def time_s(self) -> float:
        """Now, in seconds since the bag's first message."""
        return self._rel(self.now_ns)

    @property
    def start_s(self) -> float:
        return self._rel(self.start_ns)

    @property
    def end_s(self) -> float:
        return self._rel(self.end_ns)

    @property
    def finished(self) -> bool:
        return self._next is None and self.now_ns >= self.end_ns

    def advance_to(self, t_s: float) -> None:
        """Read the bag up to `t_s` (seconds since its first message; never backwards)."""
        until = max(self.now_ns, self.start_bag_ns + round(t_s * 1e9))
        while self._next is not None and self._next[1] <= until:
            self._take(self._next)
            self._next = next(self._messages, None)
        self.now_ns = until

    def advance_to_message(self, topic: str, index: int) -> None:
        """Read the bag up to the `index`-th message (from 0) of `topic`."""
        while self.counts.get(topic, 0) <= index:
            if self._next is None:
                raise SensorError(f"{self.path}: {topic} holds {self.counts.get(topic, 0)} messages; "
                                  f"index {index} is past its last")
            self._take(self._next)
            self.now_ns = max(self.now_ns, self._next[1])
            self._next = next(self._messages, None)

    def _msg(self, topic: str) -> Any:
        """The latest message of `topic`, deserialised (once)."""
        m = self.latest[topic]
        key = (topic, m.t_ns)
        if key not in self._cache:
            try:
                self._cache = {k: v for k, v in self._cache.items() if k[0] != topic}  # only the latest is kept
                self._cache[key] = self.reader.deserialize(m.raw, m.msgtype)
            except Exception as exc:  # rosbags' own errors for a damaged message
                raise SensorError(f"{self.path}: a {topic} message at {self._rel(m.t_ns):.3f} s does not decode "
                                  f"({' '.join(str(exc).split())})") from None
        return self._cache[key]

    def _decoded(self, topic: str, what: str, decode: Any) -> Any:
        m = self.latest[topic]
        key = (f"{what}:{topic}", m.t_ns)
        if key not in self._cache:
            self._cache = {k: v for k, v in self._cache.items() if k[0] != key[0]}
            self._cache[key] = decode(self._msg(topic), m.msgtype, topic)
        return self._cache[key]

    def _pose_in_base(self, frame_id: str) -> Pose:
        return self.tree.lookup(self.base_frame, frame_id)

    def _optional_pose(self, frame_id: str, what: str) -> Pose:
        """A sensor's frame in the base frame from tf; its own frame (identity) without tf or when tf
        does not connect it, said once in `notes` (a wrench or scan is still useful in its own frame)."""
        if not self.topics.tf:
            return _IDENTITY
        try:
            return self._pose_in_base(frame_id)
        except SensorError as exc:
            note = f"{what}: read in its own frame {frame_name(frame_id)!r} ({exc})"
            if not any(n.startswith(f"{what}:") for n in self.notes):
                self.notes.append(note)
            return _IDENTITY

    # ---- the sensors now ----------------------------------------------------------------------------
    def frame(self, camera: str) -> RGBDFrame:
        """The camera's RGB-D frame now: the latest colour, depth and info at or before now."""
        cam = self.cameras[camera]
        msg = self._msg(cam.topic)
        rgb = self._decoded(cam.topic, "color", color_from_msg)
        h, w = rgb.shape[:2]
        info_topic = str(cam.info_topic)  # resolved when opened
        intr = self._decoded(info_topic, f"intrinsics{w}x{h}", lambda m, _t, tp: intrinsics_from_info(m, tp, (w, h)))
        meta: dict[str, Any] = {"source": "bag", "bag": str(self.path), "topic": cam.topic,
                                "index": self.counts[cam.topic] - 1, "header_stamp_s": stamp_s(msg.header),
                                "frame_id": frame_name(cam.frame_id or msg.header.frame_id)}
        depth = np.zeros((h, w), dtype=np.float32)
        if cam.depth_topic:
            depth = self._decoded(cam.depth_topic, "depth", depth_from_msg)
            if depth.shape != (h, w):
                raise SensorError(f"camera {camera}: depth ({cam.depth_topic}) is {depth.shape[1]}x{depth.shape[0]} but "
                                  f"colour ({cam.topic}) is {w}x{h}; give the depth registered to the colour image "
                                  "(a RealSense's /camera/aligned_depth_to_color/image_raw)")
            meta["depth_lag_s"] = (self.latest[cam.topic].t_ns - self.latest[cam.depth_topic].t_ns) * 1e-9
        if self.topics.tf:
            pose = self._pose_in_base(meta["frame_id"])
        else:
            pose = cam.T_base_camera or _IDENTITY
        return RGBDFrame(rgb=rgb, depth_m=depth, intrinsics=intr, T_world_camera=pose,
                         timestamp_s=self._rel(self.latest[cam.topic].t_ns), camera_name=camera, metadata=meta)

    def joint_positions_rad(self) -> NDArray[np.float64] | None:
        """The arm's joint positions now (`BagTopics.joint_names`, or the first message's joints in
        its order), each its latest finite value; None until every one has been heard."""
        if not self._joint_order or any(n not in self._joints for n in self._joint_order):
            return None
        return np.array([self._joints[n] for n in self._joint_order])

    def wrench(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """Force (N) and torque (N m) now, in the base frame with tf (else the sensor's frame); None before the first."""
        topic = self.topics.wrench
        if not topic or topic not in self.latest:
            return None
        msg = self._msg(topic)  # finite (_take keeps the last finite one)
        f, tq = msg.wrench.force, msg.wrench.torque
        force, torque = np.array([f.x, f.y, f.z], dtype=float), np.array([tq.x, tq.y, tq.z], dtype=float)
        T = self._optional_pose(msg.header.frame_id, f"wrench ({topic})")
        return T.rotation @ force, T.rotation @ torque

    def tool_pose(self) -> Pose | None:
        """The tool frame in the base frame now, from tf; None without a tool frame."""
        if not self.topics.tool_frame:
            return None
        return self._pose_in_base(self.topics.tool_frame)

    def laser_scan(self) -> LaserScan | None:
        topic = self.topics.laser
        if not topic or topic not in self.latest:
            return None
        msg = self._msg(topic)
        scan = scan_from_msg(msg)
        T = self._optional_pose(msg.header.frame_id, f"laser scan ({topic})")
        return dataclasses.replace(scan, T_world_scanner=T, timestamp_s=self._rel(self.latest[topic].t_ns))

    def close(self) -> None:
        if getattr(self.reader, "stack", None) is not None:
            self.reader.close()


__all__ = ["JOINT_STATE_TYPE", "WRENCH_TYPE", "BagCamera", "BagStream", "BagTopics"]
