"""Where the simulated receiver takes a presented object: by the part a person would use.

A person takes a tool by its handle and a container by its side or foot (the parts labelled
grasp, wrap-grasp or contain), never where the robot's jaws are, and only what lies within arm's
reach in front of them. When every such part is blocked or out of reach, the person takes the
object by any other part they can reach that does not cut (an awkward take: the handover still
succeeds, but not in the orientation the rules ask for; the judge tells the two apart).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import Pose, quat_to_matrix
from handoverkit.sim.objects import Affordance, ObjectModel
from handoverkit.sim.receiver import Receiver

HOLDING_PARTS = (Affordance.GRASP, Affordance.WRAP_GRASP, Affordance.CONTAIN)
JAW_CLEARANCE_M = 0.06  # a point this close to the robot's tool centre is under the jaws or the fingers


@dataclass(frozen=True, kw_only=True)
class TakePoint:
    position_m: NDArray[np.float64]  # world
    part: str
    by_holding_part: bool  # False: an awkward take by a utility part


def take_point(obj: ObjectModel, T_world_object: Pose, tcp_m: NDArray, receiver: Receiver) -> TakePoint | None:
    """The part centre the receiver reaches for, or None when nothing presented can be taken."""
    R, t = T_world_object.rotation, np.asarray(T_world_object.position_m)
    shoulder = receiver.shoulder_m()
    best: tuple[int, float, TakePoint] | None = None
    for part in obj.parts:
        if not part.collides or part.affordance is Affordance.CUT:
            continue
        holding = part.affordance in HOLDING_PARTS
        for p in _grip_points(part) @ R.T + t:
            if np.linalg.norm(p - np.asarray(tcp_m)) < JAW_CLEARANCE_M or not receiver.is_within_reach(p):
                continue
            key = (0 if holding else 1, float(np.linalg.norm(p - shoulder)))
            if best is None or key < best[:2]:
                best = (*key, TakePoint(position_m=p, part=part.name, by_holding_part=holding))
    return None if best is None else best[2]


def _grip_points(part) -> NDArray[np.float64]:
    """Where along a part a hand may close, in the object frame: its centre and, along its long
    axis, two points towards its ends (a handle is taken at the end nearest the person)."""
    centre = np.asarray(part.pos_m, dtype=float)
    size = np.asarray(part.size_m, dtype=float)
    if part.geom_type in ("cylinder", "capsule") and len(size) >= 2:
        half, axis = float(size[1]), np.array([0.0, 0.0, 1.0])
    elif part.geom_type in ("box", "ellipsoid") and len(size) == 3:
        k = int(np.argmax(size))
        half, axis = float(size[k]), np.eye(3)[k]
    else:
        return centre[None]
    axis = quat_to_matrix(np.asarray(part.quat_wxyz)) @ axis
    return np.array([centre, centre + 0.7 * half * axis, centre - 0.7 * half * axis])


__all__ = ["TakePoint", "take_point"]
