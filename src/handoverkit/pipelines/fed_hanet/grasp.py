"""The Fed-HANet grasp choice (seed 001, Sec. III-B and IV) as pure functions: a view's best pixel
that has depth and fits between the jaws as a 6-DoF grasp, the pre-grasp before it, the jaws' half
turn, the camera moved toward a pixel without depth, and the closed loop's step toward a re-seen target.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.geometry import Pose
from handoverkit.pipelines.fed_hanet.views import ViewCandidate, depth_at, grasp_from_pixel, jaw_width_m


@dataclass(frozen=True, kw_only=True)
class GraspChoice:
    """The chosen target: the pixel of a view and the 6-DoF grasp made from it (world frame)."""

    view: int  # index into the strategy's views
    candidate: ViewCandidate
    grasp: Pose
    surface_m: NDArray[np.float64]  # the seen surface point at the pixel
    jaw_width_m: float | None
    opening_m: float | None = None  # how wide the jaws open for it (None: fully)
    # For reports: the view the pixel is in (FPP the wrist frame, MV the re-projected view) and its
    # graspable probability per jaw angle (T x H x W, angles `thetas_deg`).
    image: RGBDFrame | None = None
    maps: NDArray[np.float32] | None = None
    thetas_deg: tuple[float, ...] = ()


PAD_HALF_WIDTH_M = 0.01  # the pads across the closing axis
PAD_REACH_M = 0.015  # the pads' front edge past the grasp point, along the approach


def jaws_clear_of(points_m: NDArray[np.float64], grasp: Pose, *, aperture_m: float, approach_m: float,
                  clearance_m: float) -> bool:
    """Whether no point lies where the open jaws pass on their way in (from `approach_m` back along
    the approach) or close: a box around the grasp, `clearance_m` wider on every side."""
    if len(points_m) == 0:
        return True
    local = (np.asarray(points_m) - np.asarray(grasp.position_m)) @ grasp.rotation
    inside = ((np.abs(local[:, 0]) < PAD_HALF_WIDTH_M + clearance_m) & (np.abs(local[:, 1]) < aperture_m / 2 + clearance_m)
              & (local[:, 2] > -approach_m - clearance_m) & (local[:, 2] < PAD_REACH_M + clearance_m))
    return not bool(inside.any())


# The gripper's body behind its fingers, about the tool centre point (tool frame: x across the
# fingers' width, y the closing axis, z the approach): the Franka Hand's, as the simulated jaw has
# it (sim/effectors/parallel_jaw.py): fingers 5.4 cm long from the palm to 1 cm past the grasp
# point, the palm 4.4 x 18 x 6 cm behind them.
FINGER_BACK_M = 0.044  # the palm's face, behind the grasp point
FINGER_SIDE_M = 0.02  # a finger and its pad, outside the jaws' opening
PALM_HALF_M = (0.022, 0.09)
PALM_DEPTH_M = 0.06


def gripper_clear_of(points_m: NDArray[np.float64], tcp: Pose, *, opening_m: float, clearance_m: float) -> bool:
    """Whether no point lies in the gripper at `tcp` (its palm, and its fingers at `opening_m`),
    grown by `clearance_m` on every side."""
    if len(points_m) == 0:
        return True
    local = (np.asarray(points_m) - np.asarray(tcp.position_m)) @ tcp.rotation
    ax, ay, az = np.abs(local[:, 0]), np.abs(local[:, 1]), local[:, 2]
    fingers = ((ax < PAD_HALF_WIDTH_M + clearance_m) & (ay < opening_m / 2 + FINGER_SIDE_M + clearance_m)
               & (az > -FINGER_BACK_M - clearance_m) & (az < PAD_REACH_M + clearance_m))
    palm = ((ax < PALM_HALF_M[0] + clearance_m) & (ay < PALM_HALF_M[1] + clearance_m)
            & (az > -FINGER_BACK_M - PALM_DEPTH_M - clearance_m) & (az < -FINGER_BACK_M + clearance_m))
    return not bool((fingers | palm).any())


def reach_clear_of(points_m: NDArray[np.float64], start_m: NDArray[np.float64], pregrasp: Pose, *,
                   clearance_m: float, opening_m: float = 0.08, grasp: Pose | None = None, samples: int = 20) -> bool:
    """Whether the gripper (`gripper_clear_of`), carried on the straight line from `start_m` to the
    pre-grasp (the spine's reach) in the pre-grasp's orientation and then, given `grasp`, on to it
    (the approach), keeps `clearance_m` from every point."""
    if len(points_m) == 0:
        return True
    legs = [(np.asarray(start_m, float), np.asarray(pregrasp.position_m, float))]
    if grasp is not None:
        legs.append((np.asarray(pregrasp.position_m, float), np.asarray(grasp.position_m, float)))
    for a, b in legs:
        for s in np.linspace(0.0, 1.0, samples):
            at = Pose(position_m=tuple((1 - s) * a + s * b), quat_wxyz=pregrasp.quat_wxyz)
            if not gripper_clear_of(points_m, at, opening_m=opening_m, clearance_m=clearance_m):
                return False
    return True


def _out_from(points_m: NDArray[np.float64], base_m: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """Horizontal distance from the robot's base."""
    d = np.asarray(points_m, float) - np.asarray(base_m, float)
    return np.linalg.norm(d[..., :2], axis=-1)


def choose_in_view(view: int, cands: list[ViewCandidate], T_world_camera: Pose, k: CameraIntrinsics,
                   depth: NDArray[Any], points_m: NDArray[np.float64], *, aperture_m: float, grasp_depth_m: float,
                   jaw_clearance_m: float, hand_m: NDArray[np.float64] | None = None,
                   base_m: NDArray[np.float64] | None = None, approach_m: float = 0.04,
                   hand_clearance_m: float = 0.01, reach_from_m: NDArray[np.float64] | None = None,
                   min_width_m: float = 0.005, near_hand_m: float = 0.15, beyond_hand_m: float = 0.05,
                   open_margin_m: float = 0.01) -> GraspChoice | None:
    """The best candidate of a view that has depth, a surface at least `min_width_m` across between
    the jaws (a thinner run is a sliver of stray points: an edge, a cloud's border) that fits jaws
    opening `aperture_m` and, given the giver's finger points `hand_m`, lies within `near_hand_m` of
    the hand (what the giver offers is in it) and, given the robot's base `base_m`, no farther out
    from it than the farthest finger and `beyond_hand_m` (past the hand is the giver's arm: the
    giver holds the object out toward the robot), keeps the jaws clear of the fingers
    (`jaws_clear_of`) and, with `reach_from_m` (where the reach starts), the gripper on its reach
    too (`reach_clear_of`).

    With the giver's fingers known, the jaws open only as wide as the object needs (its width, the
    clearance each side and `open_margin_m`; `GraspChoice.opening_m`) and are checked at that
    opening: fully open jaws would rule out every grasp of a small object held in the fingers."""
    hand_centre = np.median(hand_m, axis=0) if hand_m is not None and len(hand_m) else None
    hand_out = float(np.max(_out_from(hand_m, base_m))) if hand_m is not None and len(hand_m) and base_m is not None else None
    for c in cands:
        d = depth_at(depth, *c.pixel)
        if d is None:
            continue
        grasp, surface = grasp_from_pixel(T_world_camera, k, c.pixel, d, c.theta_deg, grasp_depth_m=grasp_depth_m)
        if hand_centre is not None and float(np.linalg.norm(surface - hand_centre)) > near_hand_m:
            continue  # not what the giver holds out
        if hand_out is not None and _out_from(surface, base_m) > hand_out + beyond_hand_m:
            continue  # past the hand: the giver's wrist or arm
        width = jaw_width_m(points_m, grasp, reach_m=aperture_m / 2 + 0.03)
        if width is None or width < min_width_m:
            continue  # nothing solid between the jaws
        if width + 2 * jaw_clearance_m > aperture_m:
            continue  # the wide side: the seed grips large objects by their narrowest side
        opening = min(aperture_m, width + 2 * jaw_clearance_m + open_margin_m) if hand_centre is not None else None
        if hand_m is not None and not jaws_clear_of(hand_m, grasp, aperture_m=opening or aperture_m,
                                                    approach_m=approach_m, clearance_m=hand_clearance_m):
            continue  # the giver's fingers are where the jaws go
        if hand_m is not None and reach_from_m is not None and not reach_clear_of(
                hand_m, reach_from_m, backed_off(grasp, approach_m), clearance_m=hand_clearance_m,
                opening_m=opening or aperture_m, grasp=grasp):
            continue  # the reach to it would pass through the giver's hand
        return GraspChoice(view=view, candidate=c, grasp=grasp, surface_m=surface, jaw_width_m=width, opening_m=opening)
    return None


def followed_target(cands: list[ViewCandidate], frame: RGBDFrame, surface_m: NDArray[np.float64], *, gate_m: float,
                    max_step_m: float) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The closed loop's step: the first re-predicted pixel with depth whose surface point lies within
    `gate_m` of the target's (`surface_m`), as (shift, new surface point), the shift at most
    `max_step_m` long; None when no candidate is that near (another grasp)."""
    for c in cands:
        d = depth_at(frame.depth_m, *c.pixel)
        if d is None:
            continue
        _, surface = grasp_from_pixel(frame.T_world_camera, frame.intrinsics, c.pixel, d, c.theta_deg, grasp_depth_m=0.0)
        if float(np.linalg.norm(surface - surface_m)) < gate_m:
            shift = surface - surface_m
            length = float(np.linalg.norm(shift))
            if length > max_step_m:
                shift, surface = shift * (max_step_m / length), surface_m + shift * (max_step_m / length)
            return shift, surface
    return None


def backed_off(pose: Pose, distance_m: float) -> Pose:
    return Pose(position_m=tuple(np.asarray(pose.position_m) - pose.rotation[:, 2] * distance_m), quat_wxyz=pose.quat_wxyz)


def flipped(pose: Pose) -> Pose:
    R = pose.rotation @ np.diag([-1.0, -1.0, 1.0])
    return Pose.from_matrix(np.block([[R, np.asarray(pose.position_m)[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))


def closer_camera(frame: RGBDFrame, pixel: tuple[int, int], step_m: float) -> Pose:
    """The camera pose `step_m` nearer along the ray through `pixel`, same orientation."""
    k, T = frame.intrinsics, frame.T_world_camera
    ray = np.array([(pixel[0] - k.cx_px) / k.fx_px, (pixel[1] - k.cy_px) / k.fy_px, 1.0])
    ray = T.rotation @ (ray / np.linalg.norm(ray))
    return Pose(position_m=tuple(np.asarray(T.position_m) + step_m * ray), quat_wxyz=T.quat_wxyz)


__all__ = ["GraspChoice", "backed_off", "choose_in_view", "closer_camera", "flipped", "followed_target", "gripper_clear_of",
           "jaws_clear_of", "reach_clear_of"]
