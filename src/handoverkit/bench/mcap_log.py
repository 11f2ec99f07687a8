"""ROS 2 recordings (.mcap) of episodes, to open in Foxglove or to play with `ros2 bag play`.

`McapLogger` writes one MCAP file of standard ROS 2 messages (bench/ros_messages.py) with the
rosbag2 writer of the `rosbags` package (its MCAP storage, zstd-compressed chunks, the message
definitions embedded). `McapRobot` wraps any Robot and writes what it senses while a pipeline
drives it: every camera frame read (colour, depth, camera info, the camera's pose), every laser
scan, and every `STEP_PERIOD_S` the joints, the tool's pose and the wrist wrench. `EpisodeMcap`
is the episode's recording (bench/recording.py): that robot, plus in simulation the overview
camera and the giver's hand as the simulator knows it, plus what the policy decided (its phases,
the hand and box it perceived, its planned pregrasp). docs/viewer.md lists the topics.

Time is the robot's (simulated seconds since the episode began) in every stamp and as each
message's log time, so a bag played with `--clock` runs on the episode's own clock.
"""
from __future__ import annotations

import os
import shutil
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from handoverkit.bench import ros_messages as ros
from handoverkit.bench.recording import IMAGE_PERIOD_S, STEP_PERIOD_S, CameraWatch, Every, PolicyWatch
from handoverkit.control.robots.base import Robot
from handoverkit.control.robots.passthrough import PassThroughRobot
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.base import CameraSource

if TYPE_CHECKING:
    from handoverkit.bench.replay import ReplayResult
    from handoverkit.core.observations import OrientedBox
    from handoverkit.core.outcomes import EpisodeOutcome
    from handoverkit.perception.chain import ChainResult
    from handoverkit.sim.world import SimWorld

HAND_PERIOD_S = 0.1  # the giver's hand (simulator truth): 10 Hz
WORLD, BASE, TOOL = "world", "base", "tool"  # frame ids; a camera's is `optical_frame(name)`
TF, TF_STATIC = "/tf", "/tf_static"
JOINT_STATES = "/joint_states"
WRENCH = "/wrist/wrench"
EVENTS = "/handoverkit/events"
GRASP = "/handoverkit/grasp"
GIVER_HAND = "/handoverkit/giver_hand"
PERCEIVED_HAND = "/handoverkit/perception/hand"
PERCEIVED_OBJECT = "/handoverkit/perception/object"
SCAN = "/scan"
GRASP_ARROW_M = 0.08  # the pregrasp is drawn as an arrow along its approach, ending at the tool centre point
AXIS_M = 0.05
GIVER_COLOR = (0.95, 0.65, 0.5, 1.0)
PERCEIVED_COLOR = (1.0, 0.8, 0.0, 1.0)


def optical_frame(camera: str) -> str:
    return f"{camera}_optical_frame"


def camera_topics(camera: str) -> dict[str, str]:
    """A camera's topics, named as a ROS camera driver names them (depth aligned to colour)."""
    base = f"/cameras/{camera}"
    return {"color": f"{base}/color/image_raw/compressed", "color_info": f"{base}/color/camera_info",
            "depth": f"{base}/depth/image_raw", "depth_info": f"{base}/depth/camera_info"}


def check_mcap_path(path: str | Path) -> None:
    """Raises ConfigError, in one line, where an MCAP file cannot be written at `path`."""
    p = Path(path)
    where = f"cannot write the MCAP recording {p}"
    if p.suffix != ".mcap":
        raise ConfigError(f"{where}: the name must end in .mcap (Foxglove and rosbags tell the format by it)")
    if p.is_dir():
        raise ConfigError(f"{where}: it is a folder; give a file name ending in .mcap")
    parent = p.parent
    if not parent.exists():
        raise ConfigError(f"{where}: the folder {parent} does not exist (make it first)")
    if not parent.is_dir():
        raise ConfigError(f"{where}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ConfigError(f"{where}: no permission to write {p if p.exists() else 'in ' + str(parent)}")


def _latched_qos() -> Any:
    """Transient local: `ros2 bag play` republishes /tf_static so that late subscribers get it, as tf2's static broadcaster does."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(sec=0, nsec=0)
    return Qos(history=QosHistory.KEEP_LAST, depth=1, reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL, deadline=zero, lifespan=zero,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=zero, avoid_ros_namespace_conventions=False)


class McapLogger:
    """One .mcap file. Each `log_*` takes the time `t_s` it belongs to (a frame's own timestamp by
    default); topics are added as they are first written. The file appears at `path` on `close()`
    (the rosbag2 writer makes a bag folder: it is written beside `path` and its .mcap moved there),
    also after an error; an existing file at `path` is replaced."""

    def __init__(self, path: str | Path, *, name: str | None = None) -> None:
        from rosbags.rosbag2 import Writer
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin

        check_mcap_path(path)
        self.path = Path(path)
        self._folder = self.path.with_name(f".{self.path.name}.partial-{os.getpid()}")
        shutil.rmtree(self._folder, ignore_errors=True)  # a crashed run's leftovers
        self._writer = Writer(self._folder, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        if name:
            self._writer.set_custom_data("handoverkit.recording", name)
        self._guard("open", self._writer.open)
        self._connections: dict[str, Any] = {}
        self.counts: Counter[str] = Counter()  # messages written per topic
        self._closed = False

    def _guard(self, what: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except (OSError, HandoverkitError) as exc:
            raise HandoverkitError(f"MCAP recording {self.path}: could not {what}: {exc}") from None
        except Exception as exc:  # rosbags' WriterError and its serialiser's errors
            raise HandoverkitError(f"MCAP recording {self.path}: could not {what}: {type(exc).__name__}: {exc}") from None

    def write(self, topic: str, msgtype: str, msg: Any, t_s: float, *, latched: bool = False) -> None:
        """One message on `topic`, logged at `t_s` (seconds; the stamp it carries is the caller's)."""
        conn = self._connections.get(topic)
        if conn is None:
            qos = [_latched_qos()] if latched else []
            conn = self._connections[topic] = self._guard(
                f"add topic {topic}", lambda: self._writer.add_connection(topic, msgtype, typestore=ros.typestore(),
                                                                          offered_qos_profiles=qos))
        data = self._guard(f"serialise {msgtype}", lambda: ros.typestore().serialize_cdr(msg, msgtype))
        self._guard(f"write {topic}", lambda: self._writer.write(conn, max(0, round(t_s * 1e9)), data))
        self.counts[topic] += 1

    # ---- the robot's sensors ------------------------------------------------------------------
    def log_frame(self, frame: RGBDFrame, name: str | None = None, *, depth: bool = True, t_s: float | None = None) -> None:
        """The camera's pose (/tf: world -> NAME_optical_frame), its colour image (JPEG) and camera
        info and, with `depth`, its depth image (millimetres) and camera info."""
        name = name or frame.camera_name
        t = frame.timestamp_s if t_s is None else t_s
        fid, topics = optical_frame(name), camera_topics(name)
        self.write(TF, ros.TF_MESSAGE, ros.tf_message([ros.transform(t, WORLD, fid, frame.T_world_camera)]), t)
        info = ros.camera_info(t, fid, frame.intrinsics)
        self.write(topics["color"], ros.COMPRESSED_IMAGE, ros.compressed_image(t, fid, frame.rgb), t)
        self.write(topics["color_info"], ros.CAMERA_INFO, info, t)
        if depth:
            self.write(topics["depth"], ros.IMAGE, ros.depth_image(t, fid, frame.depth_m), t)
            self.write(topics["depth_info"], ros.CAMERA_INFO, info, t)

    def log_scan(self, scan: LaserScan) -> None:
        t, fid = scan.timestamp_s, scan.scanner_name
        self.write(TF, ros.TF_MESSAGE, ros.tf_message([ros.transform(t, WORLD, fid, scan.T_world_scanner)]), t)
        self.write(SCAN, ros.LASER_SCAN, ros.laser_scan(t, fid, scan), t)

    def log_base(self, t_s: float, base: Pose) -> None:
        """world -> base on /tf_static (latched): where the arm stands."""
        self.write(TF_STATIC, ros.TF_MESSAGE, ros.tf_message([ros.transform(t_s, WORLD, BASE, base)]), t_s, latched=True)

    def log_state(self, t_s: float, robot: Robot) -> None:
        """The arm's joints and the hand's (/joint_states), the tool frame (/tf: world -> tool) and
        the tared wrist wrench in the world frame, as the pipeline reads it (/wrist/wrench)."""
        q = robot.joint_positions_rad()
        names, values = [f"joint_{k + 1}" for k in range(len(q))], list(q)
        hand = robot.effector_state()
        if hand.jaw_width_m is not None:  # a parallel jaw: the distance between its pads, in metres
            names.append("jaw_width")
            values.append(hand.jaw_width_m)
        names += [f"hand_joint_{k + 1}" for k in range(len(hand.joint_positions_rad))]
        values += list(hand.joint_positions_rad)
        self.write(JOINT_STATES, ros.JOINT_STATE, ros.joint_state(t_s, names, values), t_s)
        self.write(TF, ros.TF_MESSAGE, ros.tf_message([ros.transform(t_s, WORLD, TOOL, robot.tool_pose())]), t_s)
        w = robot.wrist_wrench()
        self.write(WRENCH, ros.WRENCH_STAMPED, ros.wrench(t_s, WORLD, w.force_n, w.torque_nm), t_s)

    # ---- what the policy decided, the simulator's truth ----------------------------------------
    def log_event(self, t_s: float, text: str) -> None:
        self.write(EVENTS, ros.STRING, ros.string(text), t_s)

    def log_outcome(self, outcome: EpisodeOutcome) -> None:
        self.log_event(outcome.timings.sim_time_s, f"{outcome.episode_id}: {outcome.status.value} ({outcome.reason})")

    def log_grasp(self, t_s: float, pose: Pose, label: str = "planned pregrasp") -> None:
        """The pregrasp: an arrow along the approach (tool z) ending at the tool centre point, its
        axes (x red, y green, z blue) and a label."""
        tip = np.asarray(pose.position_m, dtype=float)
        tail = tip - GRASP_ARROW_M * pose.rotation[:, 2]
        axes, colors = ros.axes_points(pose, AXIS_M)
        markers = [ros.marker(t_s, WORLD, "grasp", 0, "ARROW", points=[tail, tip], scale=(0.008, 0.016, 0.02),
                              color=(0.2, 0.85, 0.3, 1.0)),
                   ros.marker(t_s, WORLD, "grasp", 1, "LINE_LIST", points=axes, colors=colors, scale=(0.004, 0.0, 0.0)),
                   ros.marker(t_s, WORLD, "grasp", 2, "TEXT_VIEW_FACING", pose=Pose(position_m=tuple(tail)),
                              scale=(0.0, 0.0, 0.02), text=label)]
        self.write(GRASP, ros.MARKER_ARRAY, ros.marker_array(markers), t_s)

    def log_hand(self, topic: str, t_s: float, keypoints_m: ArrayLike, *, color: ros.RGBA, ns: str) -> None:
        """MediaPipe's 21 hand keypoints in the world as spheres and the hand's bones as lines
        (fewer keypoints, e.g. those with a depth reading: spheres only)."""
        from handoverkit.perception.overlay import BONES

        kps = np.asarray(keypoints_m, dtype=float).reshape(-1, 3)
        markers = [ros.marker(t_s, WORLD, ns, 0, "SPHERE_LIST", points=kps, scale=(0.012, 0.012, 0.012), color=color)]
        if len(kps) == 21:
            bones = kps[np.array(BONES).ravel()]
            markers.append(ros.marker(t_s, WORLD, ns, 1, "LINE_LIST", points=bones, scale=(0.004, 0.0, 0.0), color=color))
        self.write(topic, ros.MARKER_ARRAY, ros.marker_array(markers), t_s)

    def log_box(self, t_s: float, box: OrientedBox, label: str) -> None:
        """The object's oriented box (world frame), translucent, labelled."""
        markers = [ros.marker(t_s, WORLD, "object", 0, "CUBE", pose=box.pose, scale=box.extent_m, color=(0.0, 0.78, 1.0, 0.5)),
                   ros.marker(t_s, WORLD, "object", 1, "TEXT_VIEW_FACING",
                              pose=Pose(position_m=tuple(np.asarray(box.center_m) + [0.0, 0.0, 0.06])),
                              scale=(0.0, 0.0, 0.02), text=label)]
        self.write(PERCEIVED_OBJECT, ros.MARKER_ARRAY, ros.marker_array(markers), t_s)

    def log_perception(self, frame: RGBDFrame, result: ChainResult, t_s: float | None = None) -> None:
        """What the perception chain found on `frame`, in the world: the hand's keypoints that have a
        depth reading, and the object's box."""
        t, T = frame.timestamp_s if t_s is None else t_s, frame.T_world_camera
        h = result.hand
        if h is not None:
            self.log_hand(PERCEIVED_HAND, t, T.transform_points(h.keypoints_camera_m[h.keypoint_valid]),
                          color=PERCEIVED_COLOR, ns="perceived")
        box = result.box_world(T)
        if box is not None:
            self.log_box(t, box, "box " + " x ".join(f"{100 * e:.1f}" for e in box.extent_m) + " cm")

    def close(self) -> None:
        """Completes the file at `path` (safe to call twice)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._guard("finish the file", self._writer.close)
            self._guard("move the file into place", lambda: os.replace(self._folder / f"{self._folder.name}.mcap", self.path))
        finally:
            shutil.rmtree(self._folder, ignore_errors=True)

    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _McapCamera:
    """A camera source whose every frame read is also logged."""

    def __init__(self, inner: CameraSource, logger: McapLogger) -> None:
        self.inner, self.name, self.logger = inner, inner.name, logger

    def read(self) -> RGBDFrame:
        frame = self.inner.read()
        self.logger.log_frame(frame, self.name)
        return frame

    def close(self) -> None:
        self.inner.close()


class McapRobot(PassThroughRobot):
    """Wraps a Robot and logs what it senses: the base once, the state every `step_period_s` of its
    time (after a tick), every camera frame and laser scan read. Closing it leaves the logger open."""

    def __init__(self, inner: Robot, logger: McapLogger, *, step_period_s: float = STEP_PERIOD_S) -> None:
        super().__init__(inner)
        self.logger = logger
        self._steps = Every(step_period_s)
        self._cameras: dict[str, _McapCamera] = {}
        logger.log_base(inner.time_s, inner.base_pose())
        self._log_state()

    def _log_state(self) -> None:
        t = self.inner.time_s
        if self._steps.due(t):
            self.logger.log_state(t, self.inner)

    def tick(self) -> None:
        self.inner.tick()
        self._log_state()

    def camera(self, name: str) -> CameraSource:
        if name not in self._cameras:
            self._cameras[name] = _McapCamera(self.inner.camera(name), self.logger)
        return self._cameras[name]

    def laser_scan(self) -> LaserScan:
        scan = self.inner.laser_scan()
        self.logger.log_scan(scan)
        return scan


class EpisodeMcap:
    """An episode's MCAP recording (an `EpisodeRecording`, bench/recording.py): `on_robot` wraps
    the robot in a `McapRobot`; `on_step(world)` logs the `camera` image every `image_period_s` (a
    camera the pipeline does not read; colour only) and the giver's hand as the simulator knows it
    every `hand_period_s`, then `on_policy`; `on_policy(t_s, policy)` logs what the policy decided
    (a replay, which has no world, calls it alone); `close(outcome)` logs the outcome and
    completes the file."""

    def __init__(self, logger: McapLogger, policy: Callable[[], Any] | None = None, *, camera: str | None = "overview",
                 step_period_s: float = STEP_PERIOD_S, image_period_s: float = IMAGE_PERIOD_S,
                 hand_period_s: float = HAND_PERIOD_S) -> None:
        self.logger, self.policy, self.step_period_s = logger, policy, step_period_s
        self._camera, self._hands = CameraWatch(camera, image_period_s), Every(hand_period_s)
        self._watch = PolicyWatch()

    def on_robot(self, robot: Robot) -> McapRobot:
        return McapRobot(robot, self.logger, step_period_s=self.step_period_s)

    def on_step(self, world: SimWorld) -> None:
        t = world.time_s
        frame = self._camera.frame(world)
        if frame is not None:
            self.logger.log_frame(frame, depth=False)
        if world.scene.config.giver is not None and self._hands.due(t):
            self.logger.log_hand(GIVER_HAND, t, world.ground_truth().hand_keypoints_m, color=GIVER_COLOR, ns="giver")
        policy = self.policy() if self.policy is not None else None
        if policy is not None:
            self.on_policy(t, policy)

    __call__ = on_step

    def on_policy(self, t_s: float, policy: Any) -> None:
        news = self._watch.poll(policy)
        if news.phase is not None:
            self.logger.log_event(t_s, f"phase {news.phase}")
        if news.perception is not None and news.perception.chain is not None:  # the soft pipelines' hand and box
            self.logger.log_perception(news.perception.frame, news.perception.chain)
        if news.plan is not None:
            self.logger.log_grasp(t_s, news.plan.pregrasp)

    def close(self, outcome: EpisodeOutcome | None) -> None:
        try:
            if outcome is not None:
                self.logger.log_outcome(outcome)
        finally:
            self.logger.close()


def replay_to_mcap(folder: str | Path, path: str | Path) -> ReplayResult:
    """`handoverkit replay DIR --mcap FILE.mcap`: `bench.replay.replay` of the recording, with what
    the replayed robot sensed and what the replayed policy decided written to `path`."""
    from handoverkit.bench.replay import replay

    recording = EpisodeMcap(McapLogger(path, name=f"replay {folder}"))
    try:
        return replay(folder, on_robot=recording.on_robot, on_step=recording.on_policy)
    finally:
        recording.close(None)


__all__ = ["EVENTS", "GIVER_HAND", "GRASP", "JOINT_STATES", "PERCEIVED_HAND", "PERCEIVED_OBJECT", "SCAN", "TF",
           "TF_STATIC", "WRENCH", "EpisodeMcap", "McapLogger", "McapRobot", "camera_topics", "check_mcap_path",
           "optical_frame", "replay_to_mcap"]
