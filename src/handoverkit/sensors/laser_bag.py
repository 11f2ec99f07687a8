"""2D laser scans from ROS 1 (`.bag`) and ROS 2 (a folder with `metadata.yaml`, or its `.db3` / `.mcap`
file) bags, read without ROS by the pure-Python `rosbags` package.

`sensor_msgs/LaserScan` messages become `core.scan.LaserScan` in the scanner frame (the bag has no
robot pose: `T_world_scanner` is the identity). ROS marks a missing return by a range outside
[range_min, range_max] (often 0, inf or NaN); all of them read +inf here, handoverkit's "no return".
Optional labels: a `geometry_msgs/PoseArray` topic paired with the scans one to one in order (the
leg_tracker project's `/leg_cluster_positions`, x and y in the laser frame).
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.bag_file import bag_topics, open_bag, stamp_s, topic_listing

LASER_SCAN_TYPE = "sensor_msgs/msg/LaserScan"
POSE_ARRAY_TYPE = "geometry_msgs/msg/PoseArray"
_IDENTITY = Pose(position_m=(0.0, 0.0, 0.0))


@dataclass(frozen=True, kw_only=True)
class BagScan:
    """One scan of a bag, its index there, and the labelled points paired with it (None: no labels topic)."""

    index: int
    scan: LaserScan
    labels_m: NDArray[np.float64] | None = None  # (K, 2) x, y in the scanner frame


def scan_from_msg(msg: Any) -> LaserScan:
    """A `sensor_msgs/LaserScan` message (as `rosbags` deserialises it) as a LaserScan."""
    r = np.asarray(msg.ranges, dtype=float).ravel()
    inc = float(msg.angle_increment)
    if r.size == 0 or not math.isfinite(inc) or inc == 0.0:
        raise SensorError(f"a LaserScan message with {r.size} ranges and angle_increment {inc} has no beams to read")
    angles = float(msg.angle_min) + inc * np.arange(r.size)
    lo, hi = float(msg.range_min), float(msg.range_max)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(r) & (r >= lo) & (r <= hi) & (r > 0.0)
    return LaserScan(angles_rad=angles, ranges_m=np.where(valid, r, np.inf), T_world_scanner=_IDENTITY,
                     timestamp_s=stamp_s(msg.header), range_min_m=lo,
                     range_max_m=hi if math.isfinite(hi) else math.inf, scanner_name=str(msg.header.frame_id) or "laser")


def scan_topics(path: str | Path) -> list[str]:
    """The bag's sensor_msgs/LaserScan topics, sorted."""
    reader = open_bag(Path(path))
    try:
        return sorted(t for t, m in bag_topics(reader).items() if m == LASER_SCAN_TYPE)
    finally:
        reader.close()


def _pick_scan_topic(path: Path, topics: dict[str, str], scan_topic: str | None) -> str:
    scans = sorted(t for t, m in topics.items() if m == LASER_SCAN_TYPE)
    if scan_topic is None:
        if not scans:
            raise SensorError(f"{path} holds no sensor_msgs/LaserScan topic; its topics: {topic_listing(topics)}")
        if len(scans) > 1:
            raise SensorError(f"{path} holds several LaserScan topics ({', '.join(scans)}); pick one with --scan-topic")
        return scans[0]
    if scan_topic not in topics:
        raise SensorError(f"{path} has no topic {scan_topic}; its topics: {topic_listing(topics)}")
    if topics[scan_topic] != LASER_SCAN_TYPE:
        raise SensorError(f"{path}: topic {scan_topic} holds {topics[scan_topic]}, not sensor_msgs/LaserScan; "
                          f"LaserScan topics: {', '.join(scans) or 'none'}")
    return scan_topic


def read_bag_scans(path: str | Path, *, scan_topic: str | None = None,
                   labels_topic: str | None = None) -> Iterator[BagScan]:
    """Every scan of `scan_topic` (the bag's only LaserScan topic by default) in bag order.

    With `labels_topic` (a PoseArray topic present in the bag), the labels of scan k are its k-th
    message; a scan past the last label gets an empty (0, 2) array. SensorError for a missing bag,
    an unreadable file, a missing or wrong topic, or no LaserScan topic; the message names the
    topics the bag holds.
    """
    path = Path(path)
    reader = open_bag(path)
    try:
        topics = bag_topics(reader)
        topic = _pick_scan_topic(path, topics, scan_topic)
        if labels_topic is not None:
            if labels_topic not in topics:
                raise SensorError(f"{path} has no labels topic {labels_topic}; its topics: {topic_listing(topics)}")
            if topics[labels_topic] != POSE_ARRAY_TYPE:
                raise SensorError(f"{path}: labels topic {labels_topic} holds {topics[labels_topic]}, "
                                  f"not geometry_msgs/PoseArray")
        wanted = [c for c in reader.connections if c.topic in (topic, labels_topic)]
        # Scans wait here until their labels arrive (bags interleave the two topics), so the stream stays lazy.
        scans: deque[LaserScan] = deque()
        labels: deque[NDArray[np.float64]] = deque()
        index = 0
        for con, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, con.msgtype)
            if con.topic == topic:
                scans.append(scan_from_msg(msg))
            else:
                pts = [(float(p.position.x), float(p.position.y)) for p in msg.poses]
                labels.append(np.array(pts, dtype=float).reshape(-1, 2))
            while scans and (labels_topic is None or labels):
                yield BagScan(index=index, scan=scans.popleft(), labels_m=labels.popleft() if labels_topic else None)
                index += 1
        while scans:
            yield BagScan(index=index, scan=scans.popleft(), labels_m=np.zeros((0, 2)) if labels_topic else None)
            index += 1
    finally:
        reader.close()


def count_scans(path: str | Path, scan_topic: str | None = None) -> int:
    """How many messages the scan topic holds (from the bag's index, nothing deserialised)."""
    path = Path(path)
    reader = open_bag(path)
    try:
        topic = _pick_scan_topic(path, bag_topics(reader), scan_topic)
        return sum(int(c.msgcount) for c in reader.connections if c.topic == topic)
    finally:
        reader.close()


def person_from_labels(labels_m: NDArray[np.float64], max_pair_m: float = 0.5) -> NDArray[np.float64] | None:
    """The labelled person: the midpoint of the two nearest labelled legs within `max_pair_m` of each
    other, else the nearest labelled leg (to the scanner); None without labels."""
    p = np.asarray(labels_m, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return None
    if len(p) >= 2:
        d = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(len(p)) * 1e9
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        if d[i, j] <= max_pair_m:
            return (p[i] + p[j]) / 2
    return p[int(np.argmin(np.linalg.norm(p, axis=1)))]


def read_many(paths: Sequence[str | Path], **kw: Any) -> Iterator[tuple[Path, BagScan]]:
    for p in paths:
        for s in read_bag_scans(p, **kw):
            yield Path(p), s


__all__ = ["LASER_SCAN_TYPE", "POSE_ARRAY_TYPE", "BagScan", "count_scans", "person_from_labels", "read_bag_scans",
           "read_many", "scan_from_msg", "scan_topics"]
