"""Robot-to-human delivery: PRESENT asks the strategy where to present the held object (it finds
the receiver and chooses the orientation) and carries it there; WAIT_TAKE waits for the
receiver's pull on the wrist (never a timer); OPEN lets go; the open hand backs out (BACK_OUT)
and goes home (GO_HOME)."""
from __future__ import annotations

import time
from typing import cast

import numpy as np

from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.retry import back_out_once_open
from handoverkit.control.handover.state import SpineState
from handoverkit.control.motion import CartesianMove, JointMove, line_followable
from handoverkit.control.reach import reach
from handoverkit.control.robots.base import Robot
from handoverkit.control.sensing import Debounced
from handoverkit.core.effector import SetClosure
from handoverkit.core.errors import PerceptionError, PlanningError
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus


def start(spine: SpineState, robot: Robot) -> None:
    """The hold is confirmed: carry the object to the presentation pose."""
    t0 = time.perf_counter()
    try:
        pose = spine.strategy.presentation_pose(robot, spine.object_in_tool)
    except PerceptionError as exc:
        spine.fail(EpisodeStatus.PERCEPTION_FAILURE, str(exc))
        return
    except PlanningError as exc:
        spine.fail(EpisodeStatus.PLANNING_FAILURE, str(exc))
        return
    finally:
        spine.report.planning_s += time.perf_counter() - t0
    spine.enter(Phase.PRESENT)
    # A straight tool line where IK follows it step by step; else in joint space (the object
    # may turn by half a turn on the way, which a straight line cannot always pass within the
    # joint limits).
    cfg, q_now = spine.config, robot.joint_positions_rad()
    if line_followable(robot, robot.tool_pose(), pose, q_now):
        spine.event("present along a straight tool line")
        spine.motion.start(pose, cfg.present_speed_mps, angular_speed_rps=cfg.present_angular_speed_rps)
        return
    for seed in (q_now, robot.home_joints_rad):
        reached = reach(robot, (pose,), (seed,))
        if not reached:
            continue
        try:
            path = robot.plan_joint_path(reached.q_rad, time_budget_s=cfg.planning_budget_s)
        except PlanningError as exc:
            spine.event(f"no joint path to the presentation pose from this IK branch: {exc}")
            continue
        spine.event(f"present along a joint path of {len(path)} waypoints")
        spine.motion.start_joints(pose, path, cfg.present_joint_speed_rps)
        return
    spine.fail(EpisodeStatus.PLANNING_FAILURE, "the presentation pose is out of the arm's reach along any "
                                               "collision-free joint path")


def on_present(spine: SpineState, robot: Robot) -> None:
    move = cast(CartesianMove | JointMove, spine.motion.move)  # started with PRESENT
    if spine.believed_held is False and spine.motion.elapsed_s >= 0.9 * move.duration_s:
        # A receiver who takes the object as the arm slows to its stop: let go, as in WAIT_TAKE.
        spine.event("the hold is no longer sensed at the end of the presentation: opening")
        _open(spine, robot)
    elif spine.believed_held is False:
        spine.fail(EpisodeStatus.GRASP_FAILURE, "the object slipped out of the hand on the way to the receiver")
    elif spine.motion.follow():
        spine.tare_samples = []
        spine.pull = Debounced(spine.config.take_confirm_s)
        spine.enter(Phase.WAIT_TAKE)


def on_wait_take(spine: SpineState, robot: Robot) -> None:
    cfg = spine.config
    spine.motion.hold()
    if spine.believed_held is False:
        # Taken with a twist, or slipping: either way the jaws have nothing left to keep, and
        # opening cannot hurt the receiver. The judge tells a take from a drop.
        spine.event("the hold is no longer sensed: opening")
        _open(spine, robot)
        return
    if len(spine.tare_samples) < 10:  # tared once still, so only the receiver's pull counts
        spine.tare_samples.append(robot.raw_wrist_force_n())
        if len(spine.tare_samples) == 10:
            robot.set_wrist_tare(np.mean(spine.tare_samples, axis=0))
            spine.pull.update(False, robot.time_s)  # tared: no pull yet
        return
    pulling = float(np.linalg.norm(robot.wrist_wrench().force_n)) > cfg.take_trigger_n
    if spine.pull.update(pulling, robot.time_s):
        spine.event("the receiver pulls")
        _open(spine, robot)
    elif spine.motion.elapsed_s > cfg.take_timeout_s:
        spine.fail(EpisodeStatus.TIMEOUT, f"the receiver did not take the object within {cfg.take_timeout_s:.0f} s")


def _open(spine: SpineState, robot: Robot) -> None:
    spine.enter(Phase.OPEN)
    spine.believed_held = False  # handed over: nothing is held any more, and the hold is no longer sensed
    robot.command_effector(SetClosure(closure=0.0))


def on_open(spine: SpineState, robot: Robot) -> None:
    back_out_once_open(spine, robot, Phase.BACK_OUT, logged=True)


def on_back_out(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        spine.report.finished = True
        spine.enter(Phase.GO_HOME, "home")
        home = spine.home_pose
        spine.motion.start(Pose(position_m=home.position_m, quat_wxyz=home.quat_wxyz), spine.config.transit_speed_mps)


def on_go_home(spine: SpineState, robot: Robot) -> None:
    spine.motion.follow()  # and stay there


HANDLERS = {Phase.PRESENT: on_present, Phase.WAIT_TAKE: on_wait_take, Phase.OPEN: on_open,
            Phase.BACK_OUT: on_back_out, Phase.GO_HOME: on_go_home}
