"""Human-to-robot delivery: the giver lets go (sensed at the wrist), the robot retreats (home, or
out along the approach), holds there, carries the object to the goal and keeps it there."""
from __future__ import annotations

from typing import cast

import numpy as np

from handoverkit.control.handover import retry
from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.state import SpineState
from handoverkit.control.motion import CartesianMove
from handoverkit.control.reach import first_reached
from handoverkit.control.robots.base import Robot
from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.core.outcomes import EpisodeStatus


def start(spine: SpineState, robot: Robot) -> None:
    """The hold is confirmed: wait for the giver to let go, pulling gently if so configured."""
    spine.release_sensor.reset()
    spine.enter(Phase.WAIT_RELEASE)
    if spine.config.pull_m > 0:
        tcp = robot.tool_pose()
        back = np.asarray(tcp.position_m) - spine.config.pull_m * tcp.rotation[:, 2]  # out along the approach
        spine.motion.start(Pose(position_m=tuple(back), quat_wxyz=tcp.quat_wxyz), spine.config.pull_speed_mps)


def on_wait_release(spine: SpineState, robot: Robot) -> None:
    cfg = spine.config
    if cfg.pull_m > 0:
        spine.motion.follow()  # the pull, then held at its end
    elif spine.motion.move is not None:
        spine.motion.hold()
    if spine.believed_held is False:
        retry.retry_or_fail(spine, robot, EpisodeStatus.GRASP_FAILURE, "the grasp was lost before the giver let go")
    elif spine.believed_released:
        spine.event("release sensed")
        spine.enter(Phase.LET_GO)
    elif spine.motion.elapsed_s > cfg.release_timeout_s:
        retry.retry_or_fail(spine, robot, EpisodeStatus.GRASP_FAILURE,
                            f"the giver did not let go within {cfg.release_timeout_s:.0f} s: the grasp did not feel firm")


def on_let_go(spine: SpineState, robot: Robot) -> None:
    if spine.motion.move is not None:
        spine.motion.hold()
    if spine.motion.elapsed_s >= spine.config.let_go_wait_s:
        spine.enter(Phase.RETREAT, "home" if spine.config.retreat == "home" else "back_out")
        tcp = robot.tool_pose()
        if spine.config.retreat == "home":
            # Back to the start position with the grasp's orientation kept: turning a caged
            # object over on the way would pour it out.
            goal = Pose(position_m=spine.home_pose.position_m, quat_wxyz=tcp.quat_wxyz)
            spine.motion.start(goal, spine.config.carry_speed_mps)
        else:
            retry.start_back_out(spine, robot)


def on_retreat(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        goal = cast(CartesianMove, spine.motion.move).goal
        spine.enter(Phase.HOLD_HOME)
        spine.motion.move = CartesianMove(start=goal, goal=goal, t0_s=spine.motion.clock_s, duration_s=0.0)


def on_hold_home(spine: SpineState, robot: Robot) -> None:
    spine.motion.hold()
    if spine.motion.elapsed_s >= spine.config.home_hold_s:
        spine.object_in_tool = spine.strategy.object_in_tool_m(robot, spine.object_in_tool)
        spine.enter(Phase.CARRY)
        spine.motion.start(delivery_pose(spine, robot), spine.config.carry_speed_mps)


def on_carry(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        spine.enter(Phase.DELIVER)
        spine.report.finished = True


def on_deliver(spine: SpineState, robot: Robot) -> None:
    spine.motion.hold()
    lost = spine.believed_held is False and not spine.report.failure
    if lost and not spine.report.events[-1][1].startswith("the hold is no longer sensed"):  # once, not every period
        spine.event("the hold is no longer sensed at the goal")


def delivery_pose(spine: SpineState, robot: Robot) -> Pose:
    """A tool pose that puts the held object's estimated centre at the goal, in a wrist
    orientation the arm reaches: the present one first, then turned about the vertical."""
    start = robot.tool_pose()
    goal = np.asarray(spine.task.goal_position_m)

    def turned(deg: float) -> Pose:
        R = quat_to_matrix(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), np.radians(deg))) @ start.rotation
        return Pose(position_m=tuple(goal - R @ spine.object_in_tool), quat_wxyz=tuple(matrix_to_quat(R)))
    reachable = first_reached(robot, (turned(d) for d in (0, 45, -45, 90, -90, 135, -135, 180)),
                              (robot.joint_positions_rad(),))
    return reachable or Pose(position_m=tuple(goal - start.rotation @ spine.object_in_tool), quat_wxyz=start.quat_wxyz)


HANDLERS = {Phase.WAIT_RELEASE: on_wait_release, Phase.LET_GO: on_let_go, Phase.RETREAT: on_retreat,
            Phase.HOLD_HOME: on_hold_home, Phase.CARRY: on_carry, Phase.DELIVER: on_deliver}
