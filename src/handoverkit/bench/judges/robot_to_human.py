"""The judge of robot-to-human episodes, from the simulator's truth (the affordance seed, 000,
Table III): the handover succeeds when the receiver holds the object and the robot has let go and
backed away; it is in the correct orientation when, at the moment the receiver took it, the object
was presented as the seed's rules demand:

- a tool (a grasp part and a utility part: cut, scoop, pound, support): the handle points at the
  receiver, the direction from the rest of the object to the handle within the rule tolerance
  (`grasping.orientation.RULE_TOLERANCE_DEG`) of the horizontal direction to the receiver;
- a container (contain or wrap-grasp): upright, its z axis within the same tolerance of vertical;
  a mug and a ladle are both (`grasping.orientation.rule_checks` says which rule applies).

Statuses: success (correct orientation), wrong_orientation (taken, but not as the rule demands),
object_drop (the object fell while nobody held it), and the spine's own failures.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import PolicyReport
from handoverkit.core.geometry import quat_to_matrix
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.grasping.orientation import CATEGORY_AFFORDANCES, RULE_TOLERANCE_DEG, rule_checks
from handoverkit.sim.objects import Affordance, ObjectModel
from handoverkit.sim.scene import TABLE_TOP_M
from handoverkit.sim.world import SimWorld

HELD_S = 0.5  # the receiver holds the object this long, the robot away, for a success
FELL_M = 0.15  # below its highest point this far, held by nobody: dropped
UTILITY = (Affordance.CUT, Affordance.SCOOP, Affordance.POUND, Affordance.SUPPORT)


def _centroid(obj: ObjectModel, affordances) -> NDArray[np.float64] | None:
    pts = [np.asarray(p.pos_m) for p in obj.parts if p.collides and p.affordance in affordances]
    return np.mean(pts, axis=0) if pts else None


def orientation_check(obj: ObjectModel, R_world_object: NDArray, object_m: NDArray, receiver_xy_m: NDArray) -> dict:
    """Whether an object in this orientation is presented as the seed's rules demand: which checks
    apply to its category and their tolerance come from `grasping.orientation` (the same rules the
    pipelines follow); the angles are measured here on the object's true parts."""
    to_receiver = np.array([*(np.asarray(receiver_xy_m) - np.asarray(object_m)[:2]), 0.0])
    to_receiver /= max(float(np.linalg.norm(to_receiver)), 1e-9)
    wants_handle, wants_upright = rule_checks(CATEGORY_AFFORDANCES.get(obj.category, ()))
    handle = _centroid(obj, (Affordance.GRASP,))
    rest = _centroid(obj, UTILITY + (Affordance.CONTAIN, Affordance.WRAP_GRASP))
    out: dict = {"rule": "+".join(n for n, on in (("handle-to-receiver", wants_handle), ("upright", wants_upright)) if on)}
    ok = True
    if wants_upright:
        tilt = float(np.degrees(np.arccos(np.clip(R_world_object[2, 2], -1, 1))))
        out["tilt_deg"] = round(tilt, 1)
        ok &= tilt <= RULE_TOLERANCE_DEG
    if wants_handle and handle is not None and rest is not None:
        v = R_world_object @ (handle - rest)
        ang = math.degrees(math.acos(float(np.clip(v @ to_receiver / max(np.linalg.norm(v), 1e-9), -1, 1))))
        out["handle_deg"] = round(ang, 1)
        ok &= ang <= RULE_TOLERANCE_DEG
    out["correct"] = bool(ok)
    return out


class RobotToHumanJudge:
    """Called once per control period; `step` returns (status, reason) once the episode has ended."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.highest_m = float(world.data.xpos[world.object_body][2])
        self.held_since: float | None = None
        self.orientation: dict | None = None

    def step(self, report: PolicyReport) -> tuple[EpisodeStatus, str] | None:
        w, t = self.world, self.world.time_s
        z = float(w.data.xpos[w.object_body][2])
        self.highest_m = max(self.highest_m, z)
        rec_holds, robot_holds = w.receiver_holds_object(), w.robot_holds_object()
        if self.orientation is None and w.receiver_take_quat_wxyz is not None:
            receiver = w.scene.config.receiver
            assert receiver is not None and w.receiver_take is not None  # set together when the receiver takes it
            self.orientation = orientation_check(w.scene.obj, quat_to_matrix(np.asarray(w.receiver_take_quat_wxyz)),
                                                 w.receiver_take.position_m, np.asarray(receiver.position_m))
            self.orientation["part"] = w.receiver_take.part
            self.orientation["by_holding_part"] = w.receiver_take.by_holding_part
        if not rec_holds and not robot_holds and self.highest_m > TABLE_TOP_M + 0.1 and z < self.highest_m - FELL_M:
            return EpisodeStatus.OBJECT_DROP, "the object fell while nobody held it"
        if z < TABLE_TOP_M - 0.1:
            return EpisodeStatus.OBJECT_DROP, "the object fell off the table"
        self.held_since = (self.held_since if self.held_since is not None else t) if rec_holds and not robot_holds else None
        if report.finished and self.held_since is not None and t - self.held_since >= HELD_S:
            o = self.orientation or {"correct": False, "rule": "unknown"}
            if o["correct"]:
                return EpisodeStatus.SUCCESS, f"the receiver holds the object, presented {o['rule']}"
            detail = ", ".join(f"{k} {o[k]}" for k in ("handle_deg", "tilt_deg") if k in o)
            return EpisodeStatus.WRONG_ORIENTATION, f"the receiver holds the object, but not {o['rule']} ({detail})"
        return None

    def summary(self) -> dict:
        w = self.world
        return {"orientation": self.orientation,
                "time_to_handover_s": None if w.receiver_take_time_s is None else round(w.receiver_take_time_s, 3)}


__all__ = ["RobotToHumanJudge", "orientation_check"]
