"""The robot-to-human pick and presentation choices (seed 000) as pure functions: the pick's tool
poses (the utility-part grasp and its half turn) and the pre-grasp above it, the object
orientations to try in the giver's frame per method, and the presentation's candidate tool poses
around the handover location. The arm (IK, the straight line) is asked by the strategy.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Iterator

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, quat_to_matrix


def rot_z(deg: float) -> NDArray[np.float64]:
    return quat_to_matrix(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), math.radians(deg)))


def rot_x(deg: float) -> NDArray[np.float64]:
    return quat_to_matrix(axis_angle_to_quat(np.array([1.0, 0.0, 0.0]), math.radians(deg)))


def above(pose: Pose, height_m: float) -> Pose:
    """`pose` raised `height_m` (world z), orientation kept."""
    return Pose(position_m=(pose.position_m[0], pose.position_m[1], pose.position_m[2] + height_m), quat_wxyz=pose.quat_wxyz)


def pick_poses(grasp: Pose) -> list[Pose]:
    """The grasp and the grasp turned half a turn about the tool z (the jaws are symmetric)."""
    return [Pose(position_m=grasp.position_m, quat_wxyz=tuple(matrix_to_quat(grasp.rotation @ rot_z(turn))))
            for turn in (0.0, 180.0)]


def is_tool(labels: frozenset[int]) -> bool:
    return 1 in labels and bool(labels & {2, 3, 5, 6})


def rule_orientations(labels_present: frozenset[int]) -> Iterator[NDArray[np.float64]]:
    """The rule's object orientations in the giver's frame, in the order to try them: a tool's
    handle towards the receiver, free to roll about its handle axis (and turned within the judge's
    45 deg of the receiver's direction); a container upright, free to turn about the vertical (one
    with a handle, a mug, keeps the handle on the receiver's side)."""
    from handoverkit.grasping.orientation import rule_orientation

    base = quat_to_matrix(np.asarray(rule_orientation(labels_present)))
    upright = base[2, 2] > 0.9 and not is_tool(labels_present)
    if upright:
        turns = (0, 20, -20, 40, -40) if 1 in labels_present else (0, 45, -45, 90, -90, 135, -135, 180)
        for deg in turns:
            yield rot_z(deg) @ base
    else:
        for deg in (0, 30, -30, 60, -60, 90, -90, 180):
            for yaw in (0, 20, -20):
                yield rot_z(yaw) @ base @ rot_x(deg)


def presentation_candidates(location_m: NDArray[np.float64], R_world_giver: NDArray[np.float64],
                            orientations: Iterable[NDArray[np.float64]], T_object_tool: NDArray[np.float64],
                            centre_tool_m: NDArray[np.float64]) -> list[tuple[Pose, NDArray[np.float64], NDArray[np.float64]]]:
    """(tool pose, where the object's centre goes, R_giver_object) to try, in order: the seed's
    midpoint with every orientation first (the receiver's reach matters more than the turn), then
    a little higher, lower or nearer the robot (still between the two, so the receiver's reach
    decides, not the arm's). `centre_tool_m`: the held object's centre in the tool frame."""
    towards_base = -R_world_giver[:, 0]
    locations = [location_m + d for d in (np.zeros(3), np.array([0, 0, 0.06]), np.array([0, 0, -0.06]),
                                          0.06 * towards_base, 0.06 * towards_base + np.array([0, 0, 0.06]))]
    orientations = list(orientations)
    poses = []
    for where in locations:
        for R_giver_object in orientations:
            R_world_tool = R_world_giver @ R_giver_object @ T_object_tool[:3, :3]
            poses.append((Pose(position_m=tuple(where - R_world_tool @ centre_tool_m),
                               quat_wxyz=tuple(matrix_to_quat(R_world_tool))), where, R_giver_object))
    return poses


__all__ = ["above", "is_tool", "pick_poses", "presentation_candidates", "rot_x", "rot_z", "rule_orientations"]
