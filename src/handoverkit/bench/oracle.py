"""The oracle baseline: a scripted parallel-jaw grasp planned from the ground-truth object pose.

It is the upper bound that perception-based pipelines are compared against, not a pipeline: it
reads the simulator's ground truth (the object's and the giver's geometry), which no pipeline
under test may do. The grasp search is in `oracle_grasp`; this module executes the best grasp
that the arm reaches: reach a pre-grasp, approach slowly along the tool axis, close, hold still
until the giver lets go, back out along the approach and carry the object to the goal.
"""
from __future__ import annotations

import time

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.oracle_grasp import GraspCandidate, grasp_candidates
from handoverkit.control.ik import SiteIK
from handoverkit.control.motion import CartesianMove, ToolTracker, duration_for
from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.pipelines.policy import PolicyReport, require_effector
from handoverkit.sim.effectors.base import EffectorKind
from handoverkit.sim.world import GiverState, SimWorld

PREGRASP_BACKOFF_M = 0.10
APPROACH_SPEED_MPS = 0.06  # slow enough that a jaw grazing the object does not knock it away
TRANSIT_SPEED_MPS = 0.35
BACKOUT_SPEED_MPS = 0.12
BACKOUT_M = 0.08  # out along the approach first: the way in is known to be clear of the hand
FREEZE_WITHIN_M = 0.03  # from here on the target stays put: a grazed object must not drag it along
SETTLE_S = 0.15  # at the grasp pose before closing, so the arm has stopped
CLOSE_TIMEOUT_S = 1.5
RELEASE_TIMEOUT_S = 3.0
LET_GO_WAIT_S = 0.3  # after the giver lets go, its fingers open before the robot pulls away
IK_SEEDS = 4
MAX_TRIED = 25
ARM_CLEARANCE_M = 0.01  # the arm's links (not the gripper) keep this far from the giver


class OracleParallelJaw:
    name = "oracle-parallel-jaw"
    effector_kind = EffectorKind.PARALLEL_JAW

    def reset(self, world: SimWorld) -> None:
        require_effector(world, self.name, self.effector_kind)
        self.report = PolicyReport()
        self.ik = SiteIK(world.model, world.tcp_site, world.arm_joints)
        self.q_home = world.data.qpos[world.arm_qpos].copy()
        self.tracker = ToolTracker(self.ik, self.q_home)
        self.move: CartesianMove | None = None
        self.phase_t0 = 0.0
        self.frozen: Pose | None = None
        self._plan(world)

    # ---- planning -------------------------------------------------------------------------
    def _plan(self, world: SimWorld) -> None:
        t0 = time.perf_counter()
        candidates = grasp_candidates(world)
        chosen = None
        for cand in candidates[:MAX_TRIED]:
            if self._reachable(world, cand):
                chosen = cand
                break
        self.report.planning_s += time.perf_counter() - t0
        if chosen is None:
            reason = ("no grasp fits between the jaws clear of the giver's hand" if not candidates else
                      f"none of the {min(len(candidates), MAX_TRIED)} best grasps is reachable by the arm clear of the giver")
            self.report.fail(EpisodeStatus.PLANNING_FAILURE, reason)
            return
        self.cand = chosen
        self.width = chosen.width_m
        # Keep the grasp fixed relative to the object until the final approach, so a drifting hand is tracked.
        self.offset_obj = np.linalg.inv(world.ground_truth().object_pose.matrix) @ chosen.grasp.matrix
        self.report.enter(world.time_s, "reach")
        self._move_from_tcp(world, _backed_off(chosen.grasp, PREGRASP_BACKOFF_M), TRANSIT_SPEED_MPS)

    def _reachable(self, world: SimWorld, cand: GraspCandidate) -> bool:
        qpos = world.data.qpos.copy()
        pre = _backed_off(cand.grasp, PREGRASP_BACKOFF_M)
        rng = np.random.default_rng(0)
        for attempt in range(IK_SEEDS):
            # Seeds near home: a forward reach has several IK branches, the nearest is best.
            seed = self.q_home if attempt == 0 else np.clip(
                self.q_home + rng.normal(0, 0.5, self.q_home.shape), self.ik.lo, self.ik.hi)
            res_pre = self.ik.solve(pre, seed, qpos, max_iters=300)
            if not res_pre.converged:
                continue
            res = self.ik.solve(cand.grasp, res_pre.q_rad, qpos, max_iters=300)
            if res.converged and np.abs(res.q_rad - res_pre.q_rad).max() < 0.8 and _arm_clear(world, res.q_rad):
                return True
        return False

    # ---- execution ------------------------------------------------------------------------
    def _tracked_grasp(self, world: SimWorld) -> Pose:
        if self.frozen is not None:
            return self.frozen
        return Pose.from_matrix(world.ground_truth().object_pose.matrix @ self.offset_obj)

    def _servo_to_pose(self, world: SimWorld, pose: Pose) -> None:
        q, _ = self.tracker.target(pose, world.data.qpos.copy())
        world.apply_joint_servo(q)

    def _enter(self, t: float, phase: str) -> None:
        self.report.enter(t, phase)
        self.phase_t0 = t
        self.move = None

    def act(self, world: SimWorld) -> None:
        r, t = self.report, world.time_s
        if r.failure is not None or r.finished:
            world.apply_joint_servo(self.tracker.q)
            return
        if r.phase == "reach":
            self._servo_to_pose(world, self.move.pose_at(t))
            if self.move.done(t):
                self._enter(t, "approach")
                world.set_effector(1.0 - self.cand.preshape_m / world.scene.effector.max_aperture_m)
        elif r.phase == "approach":
            self._approach(world, t)
        elif r.phase == "close":
            self._servo_to_pose(world, self.frozen)
            if world.robot_holds_object():
                self._enter(t, "wait_release")
            elif t - self.phase_t0 > CLOSE_TIMEOUT_S:
                r.fail(EpisodeStatus.GRASP_FAILURE, "the jaws closed but do not hold the object")
        elif r.phase == "wait_release":
            self._servo_to_pose(world, self.frozen)
            if world.giver_state is GiverState.RELEASED:
                self._enter(t, "let_go")
            elif t - self.phase_t0 > RELEASE_TIMEOUT_S:
                r.fail(EpisodeStatus.GRASP_FAILURE,
                       "the giver never let go: the jaws did not hold the object firmly for long enough")
        elif r.phase == "let_go":
            self._servo_to_pose(world, self.frozen)
            if t - self.phase_t0 > LET_GO_WAIT_S:
                self._enter(t, "back_out")
                self._move_from_tcp(world, _backed_off(world.tcp_pose(), BACKOUT_M), BACKOUT_SPEED_MPS)
        elif r.phase == "back_out":
            self._servo_to_pose(world, self.move.pose_at(t))
            if self.move.done(t):
                self._enter(t, "retreat")
                self._move_from_tcp(world, self._delivery_pose(world, world.tcp_pose()), TRANSIT_SPEED_MPS)
        elif r.phase == "retreat":
            self._servo_to_pose(world, self.move.pose_at(t))
            if self.move.done(t):
                r.enter(t, "deliver")
                r.finished = True

    def _delivery_pose(self, world: SimWorld, start: Pose) -> Pose:
        """A tool pose that puts the held object's centre at the goal, in a wrist orientation the arm reaches."""
        obj = np.array(world.ground_truth().object_pose.position_m)
        offset = np.array(start.position_m) - obj
        goal = np.array(world.scene.config.goal_position_m)
        qpos = world.data.qpos.copy()
        q_now = world.data.qpos[world.arm_qpos].copy()
        for deg in (0, 45, -45, 90, -90, 135, -135, 180):
            # The grasp's own orientation first; otherwise turned about the vertical, object and all.
            R = quat_to_matrix(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), np.radians(deg)))
            pose = Pose(position_m=tuple(goal + R @ offset), quat_wxyz=tuple(matrix_to_quat(R @ start.rotation)))
            if self.ik.solve(pose, q_now, qpos, max_iters=300).converged:
                return pose
        return Pose(position_m=tuple(goal + offset), quat_wxyz=start.quat_wxyz)

    def _move_from_tcp(self, world: SimWorld, goal: Pose, speed_mps: float) -> None:
        """A minimum-jerk move from where the tool is now to `goal`, starting now."""
        start = world.tcp_pose()
        self.move = CartesianMove(start=start, goal=goal, t0_s=world.time_s,
                                  duration_s=duration_for(start, goal, speed_mps))

    def _approach(self, world: SimWorld, t: float) -> None:
        goal = self._tracked_grasp(world)
        pre = _backed_off(goal, PREGRASP_BACKOFF_M)
        if self.move is None:
            self.move = CartesianMove(start=pre, goal=goal, t0_s=t,
                                      duration_s=duration_for(pre, goal, APPROACH_SPEED_MPS))
        self.move.start, self.move.goal = pre, goal
        pose = self.move.pose_at(t)
        if self.frozen is None and (np.linalg.norm(np.subtract(pose.position_m, goal.position_m)) < FREEZE_WITHIN_M
                                    or world.grasp_contacts()[0]):
            self.frozen = goal
        self._servo_to_pose(world, pose)
        if self.move.done(t) and t - self.move.t0_s > self.move.duration_s + SETTLE_S:
            self.frozen = self.frozen or goal
            self._enter(t, "close")
            world.set_effector(1.0)

    def stop(self, world: SimWorld) -> None:
        self.report.finished = True
        self.tracker.q = world.data.qpos[world.arm_qpos].copy()

    def close(self) -> None:
        """Nothing to free: the oracle reads ground truth."""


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
