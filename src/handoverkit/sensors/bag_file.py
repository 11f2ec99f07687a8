"""Opening ROS bags without ROS, with the pure-Python `rosbags` package, and the topic checks every
bag reader here shares (laser_bag.py, bag_stream.py).

A bag is a ROS 1 `.bag` file, a ROS 2 bag folder (with `metadata.yaml`), or one of its `.db3` /
`.mcap` storage files (read through its folder when `metadata.yaml` lies beside it, else on its
own: rosbags reads a lone storage file too). ROS 2 bags recorded before Iron carry no message
definitions; they are read with the Humble definitions of the standard messages.
"""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from handoverkit.core.errors import SensorError

BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def is_bag(path: str | Path) -> bool:
    """Whether `path` names a bag (by its name, or a folder holding `metadata.yaml`), not a recording folder."""
    p = Path(path)
    return p.suffix in BAG_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").is_file())


def bag_path(path: Path) -> Path:
    """The path rosbags opens for `path`: a storage file's folder when it is a full ROS 2 bag."""
    if not path.exists():
        raise SensorError(f"no such bag: {path}")
    if path.is_file() and path.suffix in (".db3", ".mcap") and (path.parent / "metadata.yaml").exists():
        return path.parent  # a ROS 2 bag is its folder
    return path


def open_bag(path: Path) -> Any:
    """An opened `rosbags.highlevel.AnyReader`; SensorError (one line) for anything it cannot read."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    try:
        reader = AnyReader([bag_path(path)], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except SensorError:
        raise
    except Exception as exc:  # rosbags raises several unrelated types for an unreadable file
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise SensorError(f"{path} is not a ROS 1 bag or ROS 2 bag folder that rosbags can read ({detail})") from None
    return reader


def bag_topics(reader: Any) -> dict[str, str]:
    """Topic -> message type (`sensor_msgs/msg/Image`) of an opened reader."""
    return {c.topic: c.msgtype for c in reader.connections}


def topic_listing(topics: dict[str, str]) -> str:
    return ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none"


def topics_of_type(topics: dict[str, str], types: Iterable[str]) -> list[str]:
    wanted = set(types)
    return sorted(t for t, m in topics.items() if m in wanted)


def require_topic(path: Path, topics: dict[str, str], topic: str, types: tuple[str, ...], what: str) -> str:
    """The message type of `topic`, checked to be one of `types`; the error names what the bag holds."""
    short = " or ".join(t.replace("/msg/", "/") for t in types)
    if topic not in topics:
        raise SensorError(f"{path} has no {what} topic {topic}; its topics: {topic_listing(topics)}")
    if topics[topic] not in types:
        same = topics_of_type(topics, types)
        raise SensorError(f"{path}: {what} topic {topic} holds {topics[topic]}, not {short}; "
                          f"{short} topics there: {', '.join(same) or 'none'}")
    return topics[topic]


def stamp_s(header: Any) -> float:
    """A ROS header's time stamp in seconds."""
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


__all__ = ["BAG_SUFFIXES", "bag_path", "bag_topics", "is_bag", "open_bag", "require_topic", "stamp_s", "topic_listing",
           "topics_of_type"]
