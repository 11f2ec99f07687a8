"""handoverkit's data as ROS 2 messages, built with the pure-Python `rosbags` message classes.

The definitions are ROS 2 Jazzy's (`rosbags.typesys.Stores.ROS2_JAZZY`); a file written with them
embeds them, so Foxglove decodes it whatever the reader's ROS version. Of the types used here only
`visualization_msgs/Marker` differs in Humble (Jazzy added texture and mesh-file fields), so a
Humble node subscribing to a replayed marker topic would misread it; every other topic is the same.

Conventions (REP 103 and 105): metres, radians, newtons, right-handed frames. A camera's frame is
handoverkit's camera frame as it is, which is ROS's optical frame (x right, y down, z forward).
geometry_msgs quaternions are (x, y, z, w): handoverkit's (w, x, y, z) is reordered here and
nowhere else. A stamp is simulated seconds since the episode began (a recording's own time).
"""
from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan

# Message types by their ROS names, as `rosbags` spells them.
COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
STRING = "std_msgs/msg/String"
LASER_SCAN = "sensor_msgs/msg/LaserScan"

DEPTH_ENCODING = "16UC1"  # depth in millimetres, 0 where there is no reading: what a RealSense driver sends
JPEG_QUALITY = 85
RGBA = tuple[float, float, float, float]  # each in [0, 1]


@cache
def typestore() -> Any:
    """The ROS 2 Jazzy message definitions (built once: it parses a few hundred of them)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _msg(msgtype: str, /, **fields: Any) -> Any:
    return typestore().types[msgtype](**fields)


def stamp(t_s: float) -> Any:
    ns = round(t_s * 1e9)
    return _msg("builtin_interfaces/msg/Time", sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(t_s: float, frame_id: str) -> Any:
    return _msg("std_msgs/msg/Header", stamp=stamp(t_s), frame_id=frame_id)


def _xyzw(pose: Pose) -> Any:
    w, x, y, z = pose.quat_wxyz
    return _msg("geometry_msgs/msg/Quaternion", x=float(x), y=float(y), z=float(z), w=float(w))


def _vector(v: ArrayLike) -> Any:
    x, y, z = (float(c) for c in np.asarray(v, dtype=float))
    return _msg("geometry_msgs/msg/Vector3", x=x, y=y, z=z)


def _point(p: ArrayLike) -> Any:
    x, y, z = (float(c) for c in np.asarray(p, dtype=float))
    return _msg("geometry_msgs/msg/Point", x=x, y=y, z=z)


def _pose(pose: Pose) -> Any:
    return _msg("geometry_msgs/msg/Pose", position=_point(pose.position_m), orientation=_xyzw(pose))


def transform(t_s: float, parent: str, child: str, pose: Pose) -> Any:
    """geometry_msgs/TransformStamped: `pose` is the child frame in the parent (T_parent_child)."""
    return _msg("geometry_msgs/msg/TransformStamped", header=header(t_s, parent), child_frame_id=child,
                transform=_msg("geometry_msgs/msg/Transform", translation=_vector(pose.position_m),
                               rotation=_xyzw(pose)))


def tf_message(transforms: Sequence[Any]) -> Any:
    return _msg(TF_MESSAGE, transforms=list(transforms))


def camera_info(t_s: float, frame_id: str, k: CameraIntrinsics) -> Any:
    """sensor_msgs/CameraInfo of a pinhole without distortion (what the simulated cameras are)."""
    K = np.array([k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0])
    P = np.array([k.fx_px, 0.0, k.cx_px, 0.0, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0])
    roi = _msg("sensor_msgs/msg/RegionOfInterest", x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return _msg(CAMERA_INFO, header=header(t_s, frame_id), height=k.height_px, width=k.width_px,
                distortion_model="plumb_bob", d=np.zeros(5), k=K, r=np.eye(3).ravel(), p=P, binning_x=0, binning_y=0,
                roi=roi)


def compressed_image(t_s: float, frame_id: str, rgb: NDArray[np.uint8], quality: int = JPEG_QUALITY) -> Any:
    """sensor_msgs/CompressedImage, JPEG: a tenth of a raw image's size, and what Foxglove shows directly."""
    import cv2

    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise SensorError(f"a {rgb.shape} colour image could not be encoded as JPEG")
    return _msg(COMPRESSED_IMAGE, header=header(t_s, frame_id), format="jpeg", data=np.asarray(buf, np.uint8).ravel())


def depth_image(t_s: float, frame_id: str, depth_m: NDArray[np.floating[Any]]) -> Any:
    """sensor_msgs/Image 16UC1: millimetres, 0 where there is no reading (NaN, inf, 0, beyond 65.5 m)."""
    mm = np.round(1000.0 * np.nan_to_num(depth_m, nan=0.0, posinf=0.0, neginf=0.0))
    mm = np.where((mm > 0) & (mm <= 65535), mm, 0).astype("<u2")
    h, w = mm.shape
    return _msg(IMAGE, header=header(t_s, frame_id), height=h, width=w, encoding=DEPTH_ENCODING, is_bigendian=0,
                step=2 * w, data=mm.view(np.uint8).ravel())


def joint_state(t_s: float, names: Sequence[str], positions: ArrayLike) -> Any:
    q = np.asarray(positions, dtype=np.float64).ravel()
    if len(q) != len(names):
        raise SensorError(f"{len(names)} joint names for {len(q)} joint positions")
    return _msg(JOINT_STATE, header=header(t_s, ""), name=list(names), position=q, velocity=np.zeros(0),
                effort=np.zeros(0))


def wrench(t_s: float, frame_id: str, force_n: ArrayLike, torque_nm: ArrayLike) -> Any:
    return _msg(WRENCH_STAMPED, header=header(t_s, frame_id),
                wrench=_msg("geometry_msgs/msg/Wrench", force=_vector(force_n), torque=_vector(torque_nm)))


def laser_scan(t_s: float, frame_id: str, scan: LaserScan) -> Any:
    """sensor_msgs/LaserScan of a sweep at evenly spaced angles; +inf where there is no return (REP 117)."""
    a = np.asarray(scan.angles_rad, dtype=float)
    step = float(np.mean(np.diff(a))) if len(a) > 1 else 0.0
    if len(a) > 2 and not np.allclose(np.diff(a), step, atol=1e-6):
        raise SensorError(f"laser {scan.scanner_name!r}: a LaserScan message needs evenly spaced angles")
    return _msg(LASER_SCAN, header=header(t_s, frame_id), angle_min=float(a[0]), angle_max=float(a[-1]),
                angle_increment=step, time_increment=0.0, scan_time=0.0, range_min=float(scan.range_min_m),
                range_max=float(scan.range_max_m), ranges=np.asarray(scan.ranges_m, dtype=np.float32),
                intensities=np.zeros(0, np.float32))


def string(text: str) -> Any:
    return _msg(STRING, data=text)


def _color(rgba: RGBA) -> Any:
    r, g, b, a = (float(c) for c in rgba)
    return _msg("std_msgs/msg/ColorRGBA", r=r, g=g, b=b, a=a)


def marker(t_s: float, frame_id: str, ns: str, marker_id: int, kind: str, *, pose: Pose | None = None,
           scale: ArrayLike = (1.0, 1.0, 1.0), color: RGBA = (1.0, 1.0, 1.0, 1.0), points: ArrayLike = (),
           colors: Sequence[RGBA] = (), text: str = "", delete_all: bool = False) -> Any:
    """One visualization_msgs/Marker; `kind` is a Marker type by name (ARROW, CUBE, SPHERE_LIST,
    LINE_LIST, TEXT_VIEW_FACING, ...). It lasts until replaced (lifetime 0); `delete_all` clears
    the namespace's markers instead."""
    m = typestore().types["visualization_msgs/msg/Marker"]
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return m(header=header(t_s, frame_id), ns=ns, id=marker_id, type=getattr(m, kind),
             action=m.DELETEALL if delete_all else m.ADD, pose=_pose(pose or Pose(position_m=(0.0, 0.0, 0.0))),
             scale=_vector(scale), color=_color(color), lifetime=_msg("builtin_interfaces/msg/Duration", sec=0, nanosec=0),
             frame_locked=False, points=[_point(p) for p in pts], colors=[_color(c) for c in colors],
             texture_resource="", texture=_msg(COMPRESSED_IMAGE, header=header(t_s, ""), format="", data=np.zeros(0, np.uint8)),
             uv_coordinates=[], text=text, mesh_resource="",
             mesh_file=_msg("visualization_msgs/msg/MeshFile", filename="", data=np.zeros(0, np.uint8)),
             mesh_use_embedded_materials=False)


def marker_array(markers: Sequence[Any]) -> Any:
    return _msg(MARKER_ARRAY, markers=list(markers))


def axes_points(pose: Pose, length_m: float) -> tuple[NDArray[np.float64], list[RGBA]]:
    """A frame's x, y, z axes as LINE_LIST points (origin, tip per axis) and colours (red, green, blue)."""
    o = np.asarray(pose.position_m, dtype=float)
    tips = o + length_m * pose.rotation.T  # row i: the tip of axis i
    pts = np.stack([np.tile(o, (3, 1)), tips], axis=1).reshape(-1, 3)
    rgb: list[RGBA] = [(0.9, 0.15, 0.15, 1.0), (0.15, 0.8, 0.15, 1.0), (0.15, 0.35, 0.9, 1.0)]
    return pts, [c for c in rgb for _ in range(2)]


def seconds(msg_stamp: Any) -> float:
    """A message stamp back in seconds (for readers of these recordings)."""
    return float(msg_stamp.sec) + 1e-9 * float(msg_stamp.nanosec)


__all__ = ["CAMERA_INFO", "COMPRESSED_IMAGE", "IMAGE", "JOINT_STATE", "LASER_SCAN", "MARKER_ARRAY", "STRING", "TF_MESSAGE",
           "WRENCH_STAMPED", "axes_points", "camera_info", "compressed_image", "depth_image", "header", "joint_state",
           "laser_scan", "marker", "marker_array", "seconds", "stamp", "string", "tf_message", "transform", "typestore", "wrench"]
