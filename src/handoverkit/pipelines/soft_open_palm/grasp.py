"""The soft open-palm grasp, planned from the object's box and the giver's hand plane (the
soft-handover seed, 004, III-B), and the baseline pinch's pose and pre-shape: pure functions.

The soft hand is placed above the box centre at a fixed offset along the hand-plane normal, its
tool z axis (the approach, out of the robot's palm) against the normal, i.e. pointing into the
giver's palm, and its tool y axis along the box's shortest in-plane side; it then descends along
its z axis. Only the box and the hand normal are used: no ground truth.

Tool frame (the soft hand's `tcp` site): z = approach (the robot palm's normal), x = along the
fingers, y = z x x (toward the thumb side).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.effector import EffectorInfo
from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.core.geometry import Pose, matrix_to_quat
from handoverkit.core.observations import OrientedBox


@dataclass(frozen=True, kw_only=True)
class SoftGraspPlan:
    """Poses in the world frame; `above` is where the descent starts, `deepest` where it ends
    if the force guard never fires."""

    above: Pose
    deepest: Pose
    descent_m: float  # distance from above to deepest, along the tool z axis
    box_center_m: NDArray[np.float64]  # world
    hand_normal: NDArray[np.float64]  # world, unit, out of the giver's palm


def box_to_world(box: OrientedBox, T_world_camera: Pose) -> OrientedBox:
    """The box expressed in the world, from the camera-frame box the perception chain returns."""
    return box.transformed(T_world_camera, "world")


def grasp_rotation(world_box: OrientedBox, preferred_x: NDArray | None = None) -> NDArray[np.float64]:
    """R_world_tool: z = -(hand normal) (the box's z axis, see perception/box.py), y = the box's
    minor in-plane axis. Of the two signs of y, the one whose x (fingers) is closer to
    `preferred_x` (default: world +x) is taken."""
    R_box = world_box.R_frame_box
    normal = R_box[:, 2]
    z = -normal
    y = R_box[:, 1] - (R_box[:, 1] @ z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    pref = np.array([1.0, 0.0, 0.0]) if preferred_x is None else np.asarray(preferred_x, float)
    if x @ pref < 0:
        x, y = -x, -y
    return np.column_stack([x, y, z])


def rotation_with_fingers_along(world_box: OrientedBox, x_dir: NDArray) -> NDArray[np.float64]:
    """R_world_tool with z = -(hand normal) and x (the fingers) along `x_dir` projected on the
    hand plane: the choice for boxes whose in-plane sides are about equal, where the seed's
    "y along the shortest side" is arbitrary."""
    z = -world_box.R_frame_box[:, 2]
    x = np.asarray(x_dir, float) - (np.asarray(x_dir, float) @ z) * z
    if np.linalg.norm(x) < 1e-6:
        raise ConfigError("the finger direction is along the hand normal; give one in the hand plane")
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def tilt_about_tool_y(tilt_rad: float) -> NDArray[np.float64]:
    """R_tool_tilted: the tool turned about its y axis so that its x axis (the fingers) dips
    `tilt_rad` toward its approach direction z. The untilted approach direction is
    `R[:, 2]`'s column of the result's transpose: (sin, 0, cos) in the tilted tool frame."""
    c, s = float(np.cos(tilt_rad)), float(np.sin(tilt_rad))
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def plan_soft_grasp(world_box: OrientedBox, *, offset_m: float, below_plane_m: float,
                    preferred_x: NDArray | None = None, rotation: NDArray | None = None,
                    tilt_rad: float = 0.0) -> SoftGraspPlan:
    """The seed's pose "above the object centre with a fixed offset" (`rotation`, if given,
    replaces the seed's tool orientation; its z must be against the hand normal): the tool sits `offset_m`
    above the box centre along the normal; the descent may go on to `below_plane_m` past the
    hand plane (the box's bottom face), where only the force guard can have stopped it.
    `tilt_rad` turns the tool about its y axis, fingertips toward the palm (`tilt_about_tool_y`);
    the descent stays along the hand normal."""
    if world_box.frame != "world":
        raise ConfigError(f"plan_soft_grasp needs a world-frame box, got frame {world_box.frame!r}")
    if offset_m <= 0 or below_plane_m < 0:
        raise ConfigError(f"offset_m must be positive and below_plane_m >= 0, got {offset_m}, {below_plane_m}")
    if not abs(tilt_rad) <= np.pi / 3:
        raise ConfigError(f"the approach tilt must be within +-60 deg, got {np.degrees(tilt_rad):.1f} deg")
    R = grasp_rotation(world_box, preferred_x) if rotation is None else np.asarray(rotation, float)
    n = -R[:, 2]
    c = np.asarray(world_box.center_m, float)
    R = R @ tilt_about_tool_y(tilt_rad) if tilt_rad else R
    q = tuple(matrix_to_quat(R))
    descent = offset_m + 0.5 * float(world_box.extent_m[2]) + below_plane_m
    above = Pose(position_m=tuple(c + offset_m * n), quat_wxyz=q)
    deepest = Pose(position_m=tuple(c + (offset_m - descent) * n), quat_wxyz=q)
    return SoftGraspPlan(above=above, deepest=deepest, descent_m=descent, box_center_m=c, hand_normal=n)


def grasp_rotations(box: OrientedBox, hand_x_world: NDArray[np.float64] | None, round_ratio: float,
                    max_across_hand_deg: float = 90.0) -> list[NDArray[np.float64]]:
    """Tool orientations to try over a world box, best first: the seed's (y along the shortest
    in-plane side, either sign), the same about the other side, and the fingers laid along the
    giver's hand (`hand_x_world`, toward its wrist first); a box whose in-plane sides are within
    `round_ratio` of each other ("round") tries the giver's hand first."""
    major, minor = float(box.extent_m[0]), float(box.extent_m[1])
    seed_rule = [grasp_rotation(box, np.array([sign, 0.0, 0.0])) for sign in (1.0, -1.0)]
    swapped_box = OrientedBox(center_m=box.center_m, R_frame_box=box.R_frame_box[:, [1, 0, 2]] * [1, -1, 1],
                              extent_m=box.extent_m[[1, 0, 2]], frame=box.frame)
    swapped = [grasp_rotation(swapped_box, np.array([sign, 0.0, 0.0])) for sign in (1.0, -1.0)]
    along_hand: list[NDArray[np.float64]] = []
    if hand_x_world is not None:
        for sign in (-1.0, 1.0):  # fingers toward the giver's wrist first, then toward its fingers
            try:
                along_hand.append(rotation_with_fingers_along(box, sign * hand_x_world))
            except HandoverkitError:
                pass
    ordered = along_hand + seed_rule + swapped if major > 0 and minor / major >= round_ratio else \
        seed_rule + swapped + along_hand
    if hand_x_world is None:
        return ordered
    # Fingers laid across the giver's hand reach past its edge, and the closing cage can wrap the
    # edge itself (soft-hand-iit, Smarties: 306 N on the little finger): such orientations are left out.
    axis = np.asarray(hand_x_world, float) / np.linalg.norm(hand_x_world)
    keep = float(np.cos(np.radians(max_across_hand_deg)))
    return [R for R in ordered if abs(float(R[:, 0] @ axis)) >= keep - 1e-9]


def approach_offset_m(box: OrientedBox, *, offset_m: float, closing_reach_m: float, clearance_m: float) -> float:
    """The seed's offset above the box centre, raised where the closing hand (reaching
    `closing_reach_m` past the tool point) would not clear the box top by `clearance_m`."""
    return max(offset_m, 0.5 * float(box.extent_m[2]) + closing_reach_m + clearance_m)


def pinch_pose(plan: SoftGraspPlan, box: OrientedBox, hand_points_world: list[NDArray[np.float64]],
               effector: EffectorInfo, palm_clearance_m: float) -> Pose:
    """Where the baseline's tool stops before it closes.

    A hand with a thumb-index synergy (`EffectorInfo.pinch_point_tool_m`) pinches: its pinch
    point goes over the box centre, at the centre's height or, if that is lower, as low as
    keeps every part of the closing pinch `palm_clearance_m` above the estimated hand plane.
    A one-synergy hand closes whole: the tool stops where the hand's whole closing motion
    stays `palm_clearance_m` above the plane."""
    n, c = np.asarray(plan.hand_normal), np.asarray(plan.box_center_m)
    half_height = 0.5 * float(box.extent_m[2])
    # The palm under the object: the box's bottom face sits on the points seen above the
    # palm, which for a ball or a brick on its side miss its lower part (points 8 mm above the
    # plane, the sides the camera does not see), so the palm is taken from the hand frames
    # of the last frames (median distance along the normal) unless they disagree with the box.
    below = [float((c - np.asarray(q)) @ n) for q in hand_points_world]
    center_height = float(np.median(below)) if below else half_height
    if not half_height <= center_height <= half_height + 0.04:
        center_height = half_height
    plane = c - center_height * n
    e, clearance = effector, palm_clearance_m
    if e.pinch_point_tool_m is not None:
        pp = np.asarray(e.pinch_point_tool_m)
        R = plan.above.rotation
        # the tool z axis points into the plane: the tool sits pp[2] above the pinch point
        pinch_height = max(center_height, e.pinch_reach_m + clearance - float(pp[2]))
        p = plane + pinch_height * n - R @ pp
    else:
        p = plane + (e.closing_reach_m + clearance) * n
    above = np.asarray(plan.above.position_m)
    if (p - above) @ n > 0:  # the pinch point must not be above the start of the approach
        p = above + (p - above) - ((p - above) @ n) * n
    return Pose(position_m=tuple(p), quat_wxyz=plan.above.quat_wxyz)


def pinch_preshape(box: OrientedBox, pinch_gaps_m: tuple[float, ...], margin_m: float) -> float:
    """The baseline's pinch pre-shape: the most closed pinch (of `pinch_gaps_m`, the pads' gap at
    evenly spaced closures from 0 to 1) whose pads stay `margin_m` clear of each side of the box's
    shorter in-plane side (like a gripper opened a little wider than the object); 0 if none does.
    Only the closures up to where the pads come closest count: past it, in free air, a hand's tips
    may swing past each other and part again, which says nothing about an object between them."""
    need = float(box.extent_m[1]) + 2 * margin_m
    closest = int(np.argmin(pinch_gaps_m)) if pinch_gaps_m else 0
    closures = np.linspace(0.0, 1.0, len(pinch_gaps_m))[:closest + 1]
    wide = [c for c, g in zip(closures, pinch_gaps_m) if g >= need]
    return float(max(wide)) if wide else 0.0


__all__ = ["SoftGraspPlan", "approach_offset_m", "box_to_world", "grasp_rotation", "grasp_rotations", "pinch_pose",
           "pinch_preshape", "plan_soft_grasp", "rotation_with_fingers_along", "tilt_about_tool_y"]
