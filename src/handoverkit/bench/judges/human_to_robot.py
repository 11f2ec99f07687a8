"""The judge of human-to-robot episodes, from the simulator's truth (DESIGN.md's protocol): after the
giver lets go, the robot holds the object and brings it to the goal region.

Statuses it decides: object_drop (the object fell below where it was offered and the robot does
not hold it, or the robot lost it after the release for `LOST_GRASP_S` while no person touches it)
grasp_failure (the policy has delivered, its "deliver" phase, while the giver still holds the object
and the robot does not, for `LOST_GRASP_S`: it came back without it) and success (held in the goal region for
`DELIVER_HOLD_S` once the policy says it is finished).
Human contact and the time limit are the episode runner's (bench/episode.py), and the Gymnasium
environments' (envs/), since each ends the motion its own way.
"""
from __future__ import annotations

import numpy as np

from handoverkit.control.handover import Phase, PolicyReport
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.sim.world import GiverState, SimWorld

DROP_BELOW_M = 0.12  # the object fell this far below where it was offered
LOST_GRASP_S = 0.3  # after the release, the robot must not lose the object for this long
DELIVER_HOLD_S = 1.0  # held in the goal region this long counts as delivered


def in_goal(world: SimWorld) -> bool:
    cfg = world.scene.config
    return float(np.linalg.norm(world.data.xpos[world.object_body] - np.array(cfg.goal_position_m))) < cfg.goal_radius_m


class HumanToRobotJudge:
    """Made when the episode starts (the object's height then is where it was offered); `step` is
    called once per control period and returns (status, reason) once the episode has ended."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.offered_z_m = float(world.data.xpos[world.object_body][2])
        self.lost_since_s: float | None = None
        self.delivered_since_s: float | None = None
        self.kept_since_s: float | None = None

    def step(self, report: PolicyReport) -> tuple[EpisodeStatus, str] | None:
        w, t = self.world, self.world.time_s
        obj_z = float(w.data.xpos[w.object_body][2])
        if obj_z < self.offered_z_m - DROP_BELOW_M and not w.robot_holds_object():
            return EpisodeStatus.OBJECT_DROP, "the object fell"
        if w.giver_state is not GiverState.RELEASED:
            # the spine's delivery (a Gymnasium agent's report is always "finished": not for it)
            kept = report.finished and report.phase == Phase.DELIVER.value and not w.robot_holds_object()
            self.kept_since_s = None if not kept else (self.kept_since_s if self.kept_since_s is not None else t)
            if self.kept_since_s is not None and t - self.kept_since_s > LOST_GRASP_S:
                return EpisodeStatus.GRASP_FAILURE, "the robot came back without the object: the giver still holds it"
            return None
        held = w.robot_holds_object()
        self.lost_since_s = None if held else (self.lost_since_s if self.lost_since_s is not None else t)
        if self.lost_since_s is not None and t - self.lost_since_s > LOST_GRASP_S and not w.object_touches_human():
            return EpisodeStatus.OBJECT_DROP, "the robot lost the object after the release"
        if report.finished and held and in_goal(w):
            self.delivered_since_s = self.delivered_since_s if self.delivered_since_s is not None else t
            if t - self.delivered_since_s >= DELIVER_HOLD_S:
                return EpisodeStatus.SUCCESS, "held in the goal region"
        return None


__all__ = ["DELIVER_HOLD_S", "DROP_BELOW_M", "LOST_GRASP_S", "HumanToRobotJudge", "in_goal"]
