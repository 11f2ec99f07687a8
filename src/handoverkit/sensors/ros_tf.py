"""A tf tree from a bag's `tf2_msgs/TFMessage`s (`/tf` and `/tf_static`), and lookups in it.

Each frame has one parent (tf's rule); a transform that arrives later for the same parent and
child replaces the earlier one, so after a bag is read up to time t the tree holds the latest
transform of each edge at or before t (the nearest earlier, as everything else in a bag replay);
`/tf_static` transforms arrive once and stay. ROS frame names
lose a leading '/' (ROS 1 wrote '/base_link'). ROS quaternions are (x, y, z, w); handoverkit's
are (w, x, y, z).
"""
from __future__ import annotations

from typing import Any

from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose

TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")  # ROS 2 and ROS 1; the same fields


def frame_name(frame_id: str) -> str:
    return str(frame_id).strip().lstrip("/")


def pose_from_transform(t: Any) -> Pose:
    """A geometry_msgs/Transform as a Pose; SensorError for a zero or non-finite quaternion."""
    p, q = t.translation, t.rotation
    try:
        return Pose(position_m=(float(p.x), float(p.y), float(p.z)),
                    quat_wxyz=(float(q.w), float(q.x), float(q.y), float(q.z)))
    except ValueError:  # Pose: not finite, or a zero quaternion
        raise SensorError(f"a transform with translation {[p.x, p.y, p.z]} and rotation (x, y, z, w) "
                          f"{[q.x, q.y, q.z, q.w]} is not a pose") from None


class TransformTree:
    """The latest transform of each tf edge; `lookup(target, source)` is T_target_source."""

    def __init__(self) -> None:
        self._parent: dict[str, tuple[str, Pose]] = {}  # child -> (parent, T_parent_child)

    def add_message(self, msg: Any) -> None:
        """Every transform of a TFMessage; a malformed one (zero quaternion, no frame) is skipped."""
        for ts in msg.transforms:
            parent, child = frame_name(ts.header.frame_id), frame_name(ts.child_frame_id)
            if not parent or not child or parent == child:
                continue
            try:
                self._parent[child] = (parent, pose_from_transform(ts.transform))
            except SensorError:
                continue  # one bad transform must not end a replay; the edge keeps its last good value

    @property
    def frames(self) -> set[str]:
        return set(self._parent) | {p for p, _ in self._parent.values()}

    def _to_root(self, frame: str) -> tuple[str, Pose]:
        """The root of `frame`'s tree and T_root_frame."""
        T = Pose(position_m=(0.0, 0.0, 0.0))
        seen = {frame}
        while frame in self._parent:
            parent, T_parent_frame = self._parent[frame]
            T = T_parent_frame.compose(T)
            if parent in seen:
                raise SensorError(f"the tf tree has a loop through {parent!r}")
            seen.add(parent)
            frame = parent
        return frame, T

    def root(self, frame: str) -> str:
        """The root of `frame`'s tree; SensorError for a frame tf does not know."""
        self._known(frame_name(frame))
        return self._to_root(frame_name(frame))[0]

    def _known(self, *frames: str) -> None:
        known = self.frames
        for f in frames:
            if f not in known:
                shown = ", ".join(sorted(known)[:12]) + (", ..." if len(known) > 12 else "")
                raise SensorError(f"tf has no frame {f!r} (yet); its frames: {shown or 'none'}")

    def lookup(self, target: str, source: str) -> Pose:
        """T_target_source: `source`'s pose in `target`; SensorError when they are not connected."""
        target, source = frame_name(target), frame_name(source)
        if target == source:
            return Pose(position_m=(0.0, 0.0, 0.0))
        self._known(target, source)
        r_t, T_root_target = self._to_root(target)
        r_s, T_root_source = self._to_root(source)
        if r_t != r_s:
            raise SensorError(f"tf connects no path from {target!r} (tree of {r_t!r}) to {source!r} (tree of {r_s!r})")
        return T_root_target.inverse().compose(T_root_source)


__all__ = ["TF_TYPES", "TransformTree", "frame_name", "pose_from_transform"]
