"""The oracle baseline: a scripted parallel-jaw grasp planned from the ground-truth object pose.

It is the upper bound that perception-based pipelines are compared against, not a pipeline: it
reads the simulator's ground truth (the object's and the giver's geometry), which no pipeline
under test may do. The grasp search is in `oracle_grasp`; this module executes the best grasp
that the arm reaches: reach a pre-grasp, approach slowly along the tool axis, close, hold still
until the giver lets go, back out along the approach and carry the object to the goal.
"""
from __future__ import annotations

from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.oracle_grasp import GraspCandidate, grasp_candidates, reach_is_clear
from handoverkit.bench.oracle_robot import GroundTruthBaseline, truth_of
from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion, SpineConfig
from handoverkit.control.motion import CartesianMove
from handoverkit.control.reach import ik_seeds, reach
from handoverkit.control.robots.base import HandoverTask, IKSolution, Robot
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.errors import PlanningError
from handoverkit.core.geometry import Pose
from handoverkit.sim.world import SimWorld

PREGRASP_BACKOFF_M = 0.10
APPROACH_SPEED_MPS = 0.06  # slow enough that a jaw grazing the object does not knock it away
TRANSIT_SPEED_MPS = 0.35
BACKOUT_SPEED_MPS = 0.12
BACKOUT_M = 0.08  # out along the approach first: the way in is known to be clear of the hand
FREEZE_WITHIN_M = 0.03  # from here on the target stays put: a grazed object must not drag it along
SETTLE_S = 0.15  # at the grasp pose before closing, so the arm has stopped
CLOSE_TIMEOUT_S = 1.5
RELEASE_TIMEOUT_S = 3.0
PULL_M = 0.03  # pulled back along the approach once held, as the pipelines it bounds (SpineConfig.pull_m)
LET_GO_WAIT_S = 0.3  # after the giver lets go, its fingers open before the robot pulls away
IK_SEEDS = 4
MAX_TRIED = 25
ARM_CLEARANCE_M = 0.01  # the arm's links (not the gripper) keep this far from the giver


class OracleParallelJaw(GroundTruthBaseline, HandoverStrategy):
    name = "oracle-parallel-jaw"
    effector_kind = EffectorKind.PARALLEL_JAW
    spine = SpineConfig(transit_speed_mps=TRANSIT_SPEED_MPS, angular_speed_rps=1.2, settle_s=0.0,
                        confirm_timeout_s=CLOSE_TIMEOUT_S, release_timeout_s=RELEASE_TIMEOUT_S, pull_m=PULL_M,
                        let_go_wait_s=LET_GO_WAIT_S, retreat="back_out", back_out_m=BACKOUT_M,
                        back_out_speed_mps=BACKOUT_SPEED_MPS, carry_speed_mps=TRANSIT_SPEED_MPS)
    world: SimWorld | None = None  # the simulator's truth, from the OracleRobot at the start

    def start(self, robot: Robot, task: HandoverTask) -> None:
        self.world = truth_of(robot)
        self.frozen: Pose | None = None
        self.last_failure = "not planned yet"
        self.trace = []

    def observe(self, robot: Robot, motion: Motion) -> bool:
        return True  # the truth is known at once

    def plan(self, robot: Robot) -> GraspPlan:
        world = cast(SimWorld, self.world)  # checked in start()
        candidates = grasp_candidates(world)
        # A reach clear of the object first; else one that may graze it on the way (the giver holds it).
        chosen = fallback = None
        for c in candidates[:MAX_TRIED]:
            if not self._reachable(robot, c):
                continue
            if reach_is_clear(world, robot.tool_pose(), _backed_off(c.grasp, PREGRASP_BACKOFF_M), c.preshape_m):
                chosen = c
                break
            fallback = fallback or c
        chosen = chosen or fallback
        if chosen is None:
            raise PlanningError("no grasp fits between the jaws clear of the giver's hand" if not candidates else
                                f"none of the {min(len(candidates), MAX_TRIED)} best grasps is reachable by the arm "
                                "clear of the giver")
        self.cand = chosen
        # Keep the grasp fixed relative to the object until the final approach, so a drifting hand is tracked.
        obj = world.ground_truth().object_pose
        self.offset_obj = np.linalg.inv(obj.matrix) @ chosen.grasp.matrix
        closure = 1.0 - chosen.preshape_m / robot.effector.max_aperture_m
        return GraspPlan(pregrasp=_backed_off(chosen.grasp, PREGRASP_BACKOFF_M),
                         preshape=SetClosure(closure=float(np.clip(closure, 0.0, 1.0))), object_center_m=obj.position_m)

    def _reachable(self, robot: Robot, cand: GraspCandidate) -> bool:
        world = cast(SimWorld, self.world)

        def no_jump_and_clear(chain: tuple[IKSolution, ...]) -> bool:
            pre, at = chain
            return bool(np.abs(at.q_rad - pre.q_rad).max() < 0.8) and _arm_clear(world, at.q_rad)
        pre = _backed_off(cand.grasp, PREGRASP_BACKOFF_M)
        return reach(robot, (pre, cand.grasp), ik_seeds(robot, IK_SEEDS), accept=no_jump_and_clear).reached

    def _tracked_grasp(self) -> Pose:
        if self.frozen is not None:
            return self.frozen
        return Pose.from_matrix(cast(SimWorld, self.world).ground_truth().object_pose.matrix @ self.offset_obj)

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        motion.move = None

    def approach(self, robot: Robot, motion: Motion) -> bool:
        """Slowly along the tool axis to the grasp, which follows the object until the jaws are
        near it; from then on it stays put, so that a grazed object does not drag it along."""
        t = motion.clock_s
        goal = self._tracked_grasp()
        pre = _backed_off(goal, PREGRASP_BACKOFF_M)
        if motion.move is None:
            motion.start(goal, APPROACH_SPEED_MPS, start=pre)
        motion.retarget(goal, start=pre)  # the grasp follows the object
        move = cast(CartesianMove, motion.move)
        pose = move.pose_at(t)
        touching = bool(cast(SimWorld, self.world).grasp_contacts()[0])
        if self.frozen is None and (np.linalg.norm(np.subtract(pose.position_m, goal.position_m)) < FREEZE_WITHIN_M
                                    or touching):
            self.frozen = goal
        robot.track_tool(pose)
        if move.done(t) and t - move.t0_s > move.duration_s + SETTLE_S:
            self.frozen = self.frozen or goal
            return True
        return False

    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        robot.command_effector(SetClosure(closure=1.0))
        robot.track_tool(cast(Pose, self.frozen))  # frozen at the end of the approach
        return True

    def object_in_tool_m(self, robot: Robot, estimate_m: NDArray[np.float64]) -> NDArray[np.float64]:
        tcp = robot.tool_pose()
        obj = np.asarray(cast(SimWorld, self.world).ground_truth().object_pose.position_m)
        return tcp.rotation.T @ (obj - np.asarray(tcp.position_m))


def _backed_off(pose: Pose, distance_m: float) -> Pose:
    return Pose(position_m=tuple(np.array(pose.position_m) - pose.rotation[:, 2] * distance_m), quat_wxyz=pose.quat_wxyz)


def _arm_clear(world: SimWorld, q_arm: NDArray) -> bool:
    """Whether the arm's links, at this configuration, keep clear of the giver."""
    m = world.model
    scratch = mujoco.MjData(m)
    scratch.qpos[:], scratch.mocap_pos[:], scratch.mocap_quat[:] = world.data.qpos, world.data.mocap_pos, world.data.mocap_quat
    scratch.qpos[world.arm_qpos] = q_arm
    mujoco.mj_kinematics(m, scratch)
    tcp = scratch.site_xpos[world.tcp_site]
    arm = [g for g in world.robot_geoms if m.body(m.geom_bodyid[g]).name.startswith("arm/")
           and (m.geom_contype[g] or m.geom_conaffinity[g]) and np.linalg.norm(scratch.geom_xpos[g] - tcp) < 0.3 + m.geom_rbound[g]]
    human = [g for g in world.human_geoms if m.geom_contype[g] or m.geom_conaffinity[g]]
    return all(mujoco.mj_geomDistance(m, scratch, a, h, 0.05, None) >= ARM_CLEARANCE_M for a in arm for h in human)
