"""The dexterous seed's grasp selection (002, Sec. V-C and V-D, Algorithm 1) before motion planning:
the approach filter, the sort by graspable score, and the collision check of the hand at the
grasp's joints against the giver's hand points.

Approach filter. The seed removes "grasps with an angle less than 85 degrees between the approach
direction and the opposite direction of the y axis", the grasps "generated on the human side". In
its set-up the giver stands on the +y side of the robot's frame, so -y is the direction from the
giver to the robot, and a grasp whose approach (the direction the hand moves in, the tool's z axis)
lies within 85 deg of it comes at the object from between the giver and the object. Here that
direction is `toward_robot`, a unit vector in the world: with the giver across the table
(frontal, at +x of the robot) it is -x; with the giver at the robot's left (lateral, +y) it is -y.
The pipeline estimates it from where the giver's hand is relative to the object (pipelines/
dexterous/grasp.py), so the same filter serves both positions, as the seed's fixed axis served its
one camera set-up.

Collision check. The seed computes the SDF between the recovered hand mesh and the human hand
points. Here the hand is the capsules-and-box model of grasping/dex_hand_model.py, whose signed
distance is exact, at the grasp's predicted joints and, because the hand sweeps from its initial
shape to the grasp, also at the taxonomy's initial joints; a grasp collides when any hand point
lies closer than `margin_m` to the hand (negative distance = inside).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.grasping.dex_hand_model import HandShape, hand_shape, signed_distance

APPROACH_FILTER_DEG = 85.0  # the seed's angle
HAND_BALL_M = 0.2  # the robot hand, open or closed, lies within this distance of its tcp


@dataclass(frozen=True, kw_only=True)
class DexGrasp:
    """One grasp candidate in the world frame (what AHG-Net predicts, moved out of the cloud frame)."""

    taxonomy: str
    score: float  # graspable probability, the seed's confidence
    position_m: NDArray[np.float64]  # tcp, world
    rotation: NDArray[np.float64]  # tcp axes as columns, world (z: the approach)
    joints_rad: NDArray[np.float64]  # 20, the predicted grasp configuration
    point_m: NDArray[np.float64]  # the object point the grasp was predicted at

    @property
    def approach(self) -> NDArray[np.float64]:
        return self.rotation[:, 2]


def grasps_from_prediction(candidates: Sequence, points_m: NDArray[np.float64]) -> list[DexGrasp]:
    """`DexGraspCandidate`s of a world-frame cloud as `DexGrasp`s (no copy of their order)."""
    return [DexGrasp(taxonomy=c.taxonomy, score=float(c.score), position_m=np.asarray(c.position_m, float),
                     rotation=quat_to_matrix(np.asarray(c.quat_wxyz, float)), joints_rad=np.asarray(c.joints_rad, float),
                     point_m=np.asarray(points_m[c.point_index], float)) for c in candidates]


def approach_allowed(approach: ArrayLike, toward_robot: ArrayLike, min_angle_deg: float = APPROACH_FILTER_DEG) -> bool:
    """False when the approach lies within `min_angle_deg` of `toward_robot` (the giver's side)."""
    a, d = np.asarray(approach, float), np.asarray(toward_robot, float)
    na, nd = float(np.linalg.norm(a)), float(np.linalg.norm(d))
    if na < 1e-9 or nd < 1e-9:
        raise ConfigError("the approach and the toward-robot direction must be non-zero vectors")
    cos = float(np.clip(a @ d / (na * nd), -1.0, 1.0))
    return bool(np.degrees(np.arccos(cos)) >= min_angle_deg)


def filter_and_sort(grasps: Sequence[DexGrasp], toward_robot: ArrayLike,
                    min_angle_deg: float = APPROACH_FILTER_DEG) -> list[DexGrasp]:
    """The seed's approach filter, then the survivors by graspable score, best first."""
    if not 0.0 <= min_angle_deg <= 180.0:
        raise ConfigError(f"min_angle_deg must be in [0, 180], got {min_angle_deg}")
    kept = [g for g in grasps if approach_allowed(g.approach, toward_robot, min_angle_deg)]
    return sorted(kept, key=lambda g: -g.score)


def hand_clearance_m(grasp: DexGrasp, hand_points_m: ArrayLike, joints_rad: ArrayLike | None = None) -> float:
    """The smallest signed distance (m) from the giver's hand points (world) to the robot hand
    placed at the grasp with `joints_rad` (default the grasp's); +inf without points."""
    pts = np.atleast_2d(np.asarray(hand_points_m, float))
    if pts.size == 0:
        return float("inf")
    local = (pts - grasp.position_m) @ grasp.rotation  # into the tcp frame
    return _nearest_m(hand_shape(grasp.joints_rad if joints_rad is None else joints_rad), local)


def _nearest_m(shape: HandShape, local_m: NDArray[np.float64]) -> float:
    """The smallest signed distance from points in the tcp frame to the hand; +inf when none is near.
    Only points near the hand can touch it: the hand fits in a 20 cm ball around the tcp."""
    near = local_m[np.linalg.norm(local_m, axis=1) < HAND_BALL_M]
    return float(signed_distance(shape, near).min()) if len(near) else float("inf")


def collides_with_hand(grasp: DexGrasp, hand_points_m: ArrayLike, *, margin_m: float = 0.005,
                       initial_joints_rad: ArrayLike | None = None) -> bool:
    """True when the robot hand at the grasp (and, given, at the taxonomy's initial joints) comes
    within `margin_m` of any of the giver's hand points."""
    if margin_m < 0:
        raise ConfigError(f"margin_m must be at least 0, got {margin_m}")
    shapes = [None] if initial_joints_rad is None else [None, initial_joints_rad]
    return any(hand_clearance_m(grasp, hand_points_m, q) < margin_m for q in shapes)


def with_shadow(points_m: ArrayLike, viewpoint_m: ArrayLike, depth_m: float, step_m: float = 0.01) -> NDArray[np.float64]:
    """The seen points and, behind each, points every `step_m` up to `depth_m` further along its
    camera ray: the part of a solid object the camera cannot see (its far side, its underside)."""
    pts = np.atleast_2d(np.asarray(points_m, float))
    if pts.size == 0 or depth_m <= 0:
        return pts
    rays = pts - np.asarray(viewpoint_m, float)
    rays /= np.maximum(np.linalg.norm(rays, axis=1, keepdims=True), 1e-9)
    steps = np.arange(1, int(np.floor(depth_m / step_m + 1e-9)) + 1) * step_m
    return np.concatenate([pts, (pts[None] + steps[:, None, None] * rays[None]).reshape(-1, 3)])


def sweep_penetration_m(grasp: DexGrasp, object_points_m: ArrayLike, joints_rad: ArrayLike, *,
                        travel_m: float, start_m: float = 0.0, step_m: float = 0.01) -> float:
    """How deep (m, 0 when clear) the points lie inside the robot hand in `joints_rad` (the
    taxonomy's initial shape) anywhere along the straight approach, from `travel_m` to `start_m`
    back along the approach from the grasp, every `step_m`. A finger sticking out ahead of the palm
    that passes through the object pushes it out of the giver's hand before the closure starts."""
    pts = np.atleast_2d(np.asarray(object_points_m, float))
    if pts.size == 0:
        return 0.0
    if not (0 <= start_m <= travel_m and step_m > 0):
        raise ConfigError(f"need 0 <= start_m <= travel_m and step_m > 0, got {start_m}, {travel_m}, {step_m}")
    local = (pts - grasp.position_m) @ grasp.rotation  # tcp frame at the grasp
    shape = hand_shape(joints_rad)
    # the hand `back` metres before the grasp sees the points `back` further along its z
    nearest = min(_nearest_m(shape, local + np.array([0.0, 0.0, back]))
                  for back in np.arange(start_m, travel_m + 1e-9, step_m))
    return max(0.0, -nearest)


__all__ = ["APPROACH_FILTER_DEG", "DexGrasp", "approach_allowed", "collides_with_hand", "filter_and_sort",
           "grasps_from_prediction", "hand_clearance_m", "sweep_penetration_m", "with_shadow"]
