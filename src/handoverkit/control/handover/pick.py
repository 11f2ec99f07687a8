"""The pick, the same in both directions: perceive until the strategy can plan, reach the
pre-grasp pose, settle (the wrist is tared), approach, close, lift, confirm the hold; then the
delivery of the strategy's direction (`HandoverSpine.deliver`)."""
from __future__ import annotations

import time
from typing import cast

import numpy as np

from handoverkit.control.handover import hand_in, retry
from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.state import SpineState
from handoverkit.control.handover.strategy import GraspPlan
from handoverkit.control.motion import JointTour
from handoverkit.control.robots.base import Robot
from handoverkit.core.errors import PlanningError
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.core.unreachable import UnreachableError


def on_perceive(spine: SpineState, robot: Robot) -> None:
    """The arm waits at home, or follows the strategy's tour to its next view (`Motion.tour`); the
    strategy observes at its cadence (`perception_period_s`), and at once when a tour has settled."""
    cfg, r, s, m = spine.config, spine.report, spine.strategy, spine.motion
    touring, arrived = isinstance(m.move, JointTour), False
    if touring:
        arrived = m.follow()
    else:
        robot.servo_joints(robot.home_joints_rad)
    t = robot.time_s
    if t - spine.perceive_since_s > cfg.perception_timeout_s:
        spine.fail(EpisodeStatus.PERCEPTION_FAILURE, f"nothing to plan from within {cfg.perception_timeout_s:.1f} s "
                                                     f"(last frame: {s.last_failure})")
        return
    if touring:
        if not arrived:
            return
        m.move = None
    elif t + 1e-9 < spine.next_frame_s:
        return
    spine.next_frame_s = t + cfg.perception_period_s
    t0 = time.perf_counter()
    try:
        ready = s.observe(robot, m)
    finally:
        r.perception_s += time.perf_counter() - t0
    if isinstance(m.move, JointTour):
        m.follow()  # a tour asked for in this observation starts in this period
    if ready:
        _plan(spine, robot)


def _plan(spine: SpineState, robot: Robot) -> None:
    t0 = time.perf_counter()
    try:
        spine.plan = spine.strategy.plan(robot)
    except UnreachableError as exc:
        spine.report.planning_s += time.perf_counter() - t0
        if spine.config.hand_in and exc.closest is not None:
            hand_in.start(spine, robot, exc)
        else:
            spine.fail(EpisodeStatus.PLANNING_FAILURE, str(exc))
        return
    except PlanningError as exc:
        spine.report.planning_s += time.perf_counter() - t0
        retry.retry_or_fail(spine, robot, EpisodeStatus.PLANNING_FAILURE, str(exc))
        return
    spine.report.planning_s += time.perf_counter() - t0
    spine.enter(Phase.REACH)
    robot.command_effector(spine.plan.preshape)
    spine.motion.start(spine.plan.pregrasp, spine.config.transit_speed_mps)


def on_reach(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        spine.tare_samples = []
        spine.enter(Phase.SETTLE)


def on_settle(spine: SpineState, robot: Robot) -> None:
    cfg, plan = spine.config, cast(GraspPlan, spine.plan)  # planned before the reach
    robot.track_tool(plan.pregrasp)
    if spine.motion.elapsed_s > cfg.settle_s - 0.1:
        spine.tare_samples.append(robot.raw_wrist_force_n())
    if spine.motion.elapsed_s >= cfg.settle_s:
        robot.set_wrist_tare(np.mean(spine.tare_samples, axis=0) if spine.tare_samples else robot.raw_wrist_force_n())
        spine.enter(Phase.APPROACH, spine.strategy.approach_label)
        spine.strategy.begin_approach(robot, spine.motion)


def on_approach(spine: SpineState, robot: Robot) -> None:
    if spine.strategy.approach(robot, spine.motion):
        spine.enter(Phase.CLOSE)


def on_close(spine: SpineState, robot: Robot) -> None:
    if spine.strategy.close_hand(robot, spine.motion):
        tcp, plan = robot.tool_pose(), cast(GraspPlan, spine.plan)  # planned before the reach
        spine.object_in_tool = tcp.rotation.T @ (np.asarray(plan.object_center_m) - np.asarray(tcp.position_m))
        if spine.config.lift_m > 0:
            spine.enter(Phase.LIFT)
            p = np.asarray(tcp.position_m) + spine.config.lift_m * np.asarray(plan.lift_direction)
            spine.motion.start(Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz), spine.config.lift_speed_mps)
        else:
            spine.enter(Phase.CONFIRM_HOLD)


def on_lift(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        spine.enter(Phase.CONFIRM_HOLD)


def on_confirm_hold(spine: SpineState, robot: Robot) -> None:
    if spine.motion.move is not None:
        spine.motion.hold()
    if spine.believed_held:
        spine.deliver(spine, robot)
    elif spine.motion.elapsed_s > spine.config.confirm_timeout_s:
        retry.retry_or_fail(spine, robot, EpisodeStatus.GRASP_FAILURE, "the hand closed but senses no object in it")


HANDLERS = {Phase.PERCEIVE: on_perceive, Phase.REACH: on_reach, Phase.SETTLE: on_settle,
            Phase.APPROACH: on_approach, Phase.CLOSE: on_close, Phase.LIFT: on_lift,
            Phase.CONFIRM_HOLD: on_confirm_hold}
