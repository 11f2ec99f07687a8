"""The spine's motion clock and the one tool move in progress, shared with the strategy."""
from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover.config import SpineConfig
from handoverkit.control.handover.report import PolicyReport
from handoverkit.control.motion import MIN_JERK_PEAK_RATIO, CartesianMove, JointMove, JointTour, duration_for
from handoverkit.control.robots.base import Robot
from handoverkit.core.geometry import Pose


class Motion:
    """The spine's motion clock and the one tool move in progress, shared with the strategy."""

    def __init__(self, robot: Robot, config: SpineConfig, report: PolicyReport) -> None:
        self.robot, self.config, self.report = robot, config, report
        self.clock_s = 0.0  # stops while the force on the person is above the safety fraction
        self.phase_t0_s = 0.0
        self.move: CartesianMove | JointMove | JointTour | None = None

    @property
    def elapsed_s(self) -> float:
        """Motion-clock time in the current phase."""
        return self.clock_s - self.phase_t0_s

    def start(self, goal: Pose, speed_mps: float, start: Pose | None = None, angular_speed_rps: float | None = None) -> None:
        start = start or self.robot.tool_pose()
        turn = self.config.angular_speed_rps if angular_speed_rps is None else angular_speed_rps
        self.move = CartesianMove(start=start, goal=goal, t0_s=self.clock_s,
                                  duration_s=duration_for(start, goal, speed_mps, turn))

    def start_joints(self, goal: Pose, path_rad: NDArray[np.float64], speed_rps: float) -> None:
        """Along a joint path (first row: where the arm is), no joint faster than `speed_rps`."""
        from handoverkit.control.planning import time_parameterize

        self.move = JointMove(trajectory=time_parameterize(path_rad, velocity_limit_rps=speed_rps), t0_s=self.clock_s,
                              goal=goal)

    def retarget(self, goal: Pose, start: Pose | None = None) -> None:
        """The tool move in progress heads for `goal` (from `start`, if given) instead, on its own
        clock: where it is along its way and when it arrives stay as they were."""
        move = cast(CartesianMove, self.move)
        self.move = CartesianMove(start=start or move.start, goal=goal, t0_s=move.t0_s, duration_s=move.duration_s)

    def tour(self, q_start_rad: NDArray[np.float64], q_goal_rad: NDArray[np.float64], duration_s: float,
             settle_s: float = 0.0) -> None:
        """While perceiving: a joint move to another view (a wrist camera's), followed by the spine
        on the motion clock, so it pauses while a person is pressed as every move does; the
        strategy is asked to observe again once the arm has settled there."""
        self.move = JointTour(q0_rad=q_start_rad, q1_rad=q_goal_rad, t0_s=self.clock_s, duration_s=duration_s,
                              settle_s=settle_s)

    def follow(self) -> bool:
        """Track the move at the motion clock; True once it has arrived."""
        move = self.move
        if isinstance(move, JointMove):
            self.robot.servo_joints(move.q_at(self.clock_s))
            return move.done(self.clock_s)
        if isinstance(move, JointTour):
            self.robot.servo_joints(move.q_at(self.clock_s))
            return move.settled(self.clock_s)
        move = cast(CartesianMove, move)  # set by start()
        self.robot.track_tool(move.pose_at(self.clock_s))
        return move.done(self.clock_s)

    def note(self, text: str) -> None:
        """An event in the episode's log, at the robot's time."""
        self.report.events.append((round(self.robot.time_s, 4), text))

    def rebase(self) -> None:
        """After the arm yielded to a person: the tool move in progress goes on from where the arm
        is now, at its own speed, instead of jumping back to the set-point it was pushed from."""
        move = self.move
        if not isinstance(move, CartesianMove) or move.done(self.clock_s):
            return
        start = self.robot.tool_pose()
        length = float(np.linalg.norm(np.subtract(move.goal.position_m, move.start.position_m)))
        # the move's peak speed (what `start` takes), not its mean
        speed = (MIN_JERK_PEAK_RATIO * length / move.duration_s if length > 1e-6 and move.duration_s > 0
                 else self.config.transit_speed_mps)
        self.start(move.goal, speed, start=start)

    def hold(self) -> None:
        """Keep the tool at the goal of the last move (or where it is)."""
        if isinstance(self.move, JointMove):
            self.robot.servo_joints(self.move.goal_rad)
            return
        if isinstance(self.move, JointTour):
            self.robot.servo_joints(self.move.q1_rad)
            return
        self.robot.track_tool(self.move.goal if self.move is not None else self.robot.tool_pose())
