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

from handoverkit.core.geometry import Pose
from handoverkit.sim.objects import Affordance, ObjectModel
from handoverkit.sim.receiver import Receiver

HOLDING_PARTS = (Affordance.GRASP, Affordance.WRAP_GRASP, Affordance.CONTAIN)
JAW_CLEARANCE_M = 0.06  # a part centre this close to the robot's tool centre is under the jaws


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
        p = R @ np.asarray(part.pos_m) + t
        if np.linalg.norm(p - np.asarray(tcp_m)) < JAW_CLEARANCE_M or not receiver.is_within_reach(p):
            continue
        holding = part.affordance in HOLDING_PARTS
        key = (0 if holding else 1, float(np.linalg.norm(p - shoulder)))
        if best is None or key < best[:2]:
            best = (*key, TakePoint(position_m=p, part=part.name, by_holding_part=holding))
    return None if best is None else best[2]


__all__ = ["TakePoint", "take_point"]
