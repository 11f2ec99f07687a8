"""The receiver's position from a 2D laser scan and the giver's frame built from it (the affordance
seed, 000, III-B).

The seed: "The receiver's 2D position is derived from the laser line scan data using a basic pass
through filter. Using the polar coordinates of the receiver, a giver's frame at the robot's base
rotated to face the receiver is computed. Both the handover location and orientation are defined
within this frame. The handover location is identified as the midpoint between the giver and receiver."

Here: (1) pass-through: keep beams with a return whose range and angle lie in the configured
windows; (2) polar to Cartesian in the scanner frame, then into the world; (3) split the returns,
in beam order, into clusters wherever neighbouring points are farther apart than `cluster_gap_m`,
keep clusters of leg size; (4) the receiver is the mean of the centres of the nearest leg cluster
and of the nearest other leg cluster within `max_leg_separation_m` of it (one cluster alone: its
centre). A scanner sees the near side of each leg, so the mean of a leg's returns sits about
0.8 of a leg radius (4-5 cm for an adult) nearer the scanner than the leg's axis;
`leg_radius_m` (default 0, the seed's plain mean) pushes each leg centre back along its beam.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose, axis_angle_to_quat
from handoverkit.core.scan import LaserScan


@dataclass(frozen=True, kw_only=True)
class ReceiverFilterConfig:
    range_min_m: float = 0.2
    range_max_m: float = 2.5  # a receiver stands within arm's reach of the robot, not across the room
    angle_min_rad: float = -math.pi / 3  # +-60 deg in front of the scanner
    angle_max_rad: float = math.pi / 3
    cluster_gap_m: float = 0.05  # neighbouring returns farther apart than this start a new cluster
    min_cluster_points: int = 3
    max_leg_width_m: float = 0.25  # clusters wider than this are walls or furniture, not legs
    max_leg_separation_m: float = 0.5  # two legs of one person stand at most this far apart
    leg_radius_m: float = 0.0  # move each leg centre this far away from the scanner (0 = off)

    def __post_init__(self) -> None:
        if not 0.0 <= self.range_min_m < self.range_max_m:
            raise ConfigError(f"need 0 <= range_min_m < range_max_m, got {self.range_min_m}, {self.range_max_m}")
        if not self.angle_min_rad < self.angle_max_rad:
            raise ConfigError(f"need angle_min_rad < angle_max_rad, got {self.angle_min_rad}, {self.angle_max_rad}")
        for name in ("cluster_gap_m", "max_leg_width_m", "max_leg_separation_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        if self.min_cluster_points < 1 or not 0.0 <= self.leg_radius_m <= 0.2:
            raise ConfigError("min_cluster_points must be >= 1 and leg_radius_m in [0, 0.2] m")


@dataclass(frozen=True, kw_only=True)
class ReceiverEstimate:
    position_m: NDArray[np.float64]  # (2,) receiver's x, y in the world
    range_m: float  # polar coordinates of the receiver in the scanner frame
    bearing_rad: float
    n_legs: int  # leg clusters used (1 or 2)
    n_points: int  # returns that passed the filter


def _clusters(points: NDArray, gap_m: float) -> list[NDArray[np.intp]]:
    if len(points) == 0:
        return []
    breaks = np.nonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) > gap_m)[0] + 1
    return np.split(np.arange(len(points)), breaks)


def estimate_receiver(scan: LaserScan, config: ReceiverFilterConfig = ReceiverFilterConfig()) -> ReceiverEstimate:
    """The receiver's world x, y from one scan; PerceptionError when no leg is in the window."""
    r = np.asarray(scan.ranges_m, dtype=float)
    a = np.asarray(scan.angles_rad, dtype=float)
    c = config
    keep = (np.isfinite(r) & (r >= c.range_min_m) & (r <= c.range_max_m)
            & (a >= c.angle_min_rad) & (a <= c.angle_max_rad))
    order = np.argsort(a[keep])
    r, a = r[keep][order], a[keep][order]
    pts = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    legs = []
    for idx in _clusters(pts, c.cluster_gap_m):
        p = pts[idx]
        if len(idx) >= c.min_cluster_points and np.linalg.norm(p[-1] - p[0]) <= c.max_leg_width_m:
            center = p.mean(axis=0)
            center = center + c.leg_radius_m * center / np.linalg.norm(center)
            legs.append(center)
    if not legs:
        raise PerceptionError(f"no leg-sized cluster in the laser scan within {c.range_min_m}-{c.range_max_m} m and "
                              f"{math.degrees(c.angle_min_rad):.0f} to {math.degrees(c.angle_max_rad):.0f} deg "
                              f"({int(keep.sum())} returns passed the filter)")
    legs = sorted(legs, key=lambda q: float(np.linalg.norm(q)))
    first = legs[0]
    partner = [q for q in legs[1:] if np.linalg.norm(q - first) <= c.max_leg_separation_m]
    used = [first] + partner[:1]
    center_scanner = np.mean(used, axis=0)
    T = scan.T_world_scanner
    world = T.rotation @ np.array([*center_scanner, 0.0]) + np.asarray(T.position_m)
    return ReceiverEstimate(position_m=world[:2], range_m=float(np.linalg.norm(center_scanner)),
                            bearing_rad=float(math.atan2(center_scanner[1], center_scanner[0])),
                            n_legs=len(used), n_points=int(keep.sum()))


@dataclass(frozen=True, kw_only=True)
class GiverFrame:
    """The giver's frame: at the robot's base, z up, x rotated (about z) to point at the receiver."""

    T_world_giver: Pose
    receiver_position_m: NDArray[np.float64]  # (2,) world x, y
    distance_m: float  # horizontal base-to-receiver distance

    def handover_location_m(self, height_m: float) -> NDArray[np.float64]:
        """The midpoint between giver and receiver (seed 000), at world height `height_m`."""
        base = np.asarray(self.T_world_giver.position_m)
        mid = (base[:2] + self.receiver_position_m) / 2
        return np.array([mid[0], mid[1], height_m])


def giver_frame(receiver_position_m: NDArray, T_world_base: Pose) -> GiverFrame:
    """The giver's frame at the robot base `T_world_base` (its position; z stays world-up), yawed by
    the receiver's bearing from the base."""
    rec = np.asarray(receiver_position_m, dtype=float)[:2]
    base = np.asarray(T_world_base.position_m)
    d = rec - base[:2]
    dist = float(np.linalg.norm(d))
    if dist < 1e-3:
        raise PerceptionError("the receiver stands on the robot base; the giver's frame has no direction")
    q = axis_angle_to_quat([0.0, 0.0, 1.0], math.atan2(d[1], d[0]))
    return GiverFrame(T_world_giver=Pose(position_m=tuple(base), quat_wxyz=tuple(q)), receiver_position_m=rec,
                      distance_m=dist)


__all__ = ["GiverFrame", "ReceiverEstimate", "ReceiverFilterConfig", "estimate_receiver", "giver_frame"]
