"""How an action moves the robot, through the `Robot` interface only (any Robot would do).

An action is a float32 vector: the arm's part, then the hand's closure.

- twist (6 + 1): tool velocity in the world frame (the arm's base is world-aligned): linear x, y, z
  in [-1, 1] x `max_linear_speed_mps`, angular x, y, z in [-1, 1] x `max_angular_speed_radps`.
  Each physics step the commanded tool pose moves by velocity x dt, inside the work space box,
  and the arm tracks it (`Robot.track_tool`: IK, then the joint servo). The commanded pose never
  runs more than `MAX_LAG_M` / `MAX_LAG_RAD` ahead of the measured one: an arm held back by a
  contact is not wound up against it.
- joints (n + 1): arm joint targets, home + action x `joint_target_range_rad` (clipped to the joint
  limits), approached at `max_joint_speed_radps` at most (`Robot.servo_joints`).
- the last value, in [0, 1]: the hand's closure (`SetClosure`: 0 open, 1 closed), for every hand.

Actions outside the space are clipped into it; a vector of the wrong length or with a NaN is an
error naming the accepted shape.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from handoverkit.control.robots.base import Robot
from handoverkit.core.effector import SetClosure
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, quat_multiply, quat_normalize, rotation_angle_rad
from handoverkit.envs.config import HandoverEnvConfig

MAX_LAG_M = 0.03
MAX_LAG_RAD = 0.3
CLOSURE_DEADBAND = 1e-3  # a closure this close to the last command is not sent again


class Actuator:
    """Turns one action into a command per physics step (`begin` once per env step, `tick` each physics step)."""

    def __init__(self, robot: Robot, config: HandoverEnvConfig) -> None:
        self.config = config
        self.mode = config.action_mode
        self.home_rad = np.asarray(robot.home_joints_rad, float)
        lo, hi = robot.joint_limits_rad
        self.joint_lo, self.joint_hi = np.asarray(lo, float), np.asarray(hi, float)
        n = 6 if self.mode == "twist" else len(self.home_rad)
        self.space = spaces.Box(low=np.array([-1.0] * n + [0.0], np.float32), high=np.ones(n + 1, np.float32),
                                dtype=np.float32)
        self.reset(robot)

    def reset(self, robot: Robot) -> None:
        self.pose = robot.tool_pose()
        self.q_cmd_rad = robot.joint_positions_rad()
        self.q_goal_rad = self.q_cmd_rad.copy()
        self.velocity = np.zeros(6)
        self.closure: float | None = None

    def begin(self, robot: Robot, action: NDArray) -> None:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.space.shape or not np.all(np.isfinite(a)):
            raise ConfigError(f"a {self.mode} action is {self.space.shape[0]} finite numbers "
                              f"({self._layout()}); got shape {a.shape}" + ("" if a.shape != self.space.shape else " with NaN or inf"))
        a = np.clip(a, self.space.low, self.space.high)
        closure = float(a[-1])
        if self.closure is None or abs(closure - self.closure) > CLOSURE_DEADBAND:
            robot.command_effector(SetClosure(closure=closure))
            self.closure = closure
        c = self.config
        if self.mode == "twist":
            self.velocity = np.concatenate([a[:3] * c.max_linear_speed_mps, a[3:6] * c.max_angular_speed_radps])
        else:
            self.q_goal_rad = np.clip(self.home_rad + a[:-1] * c.joint_target_range_rad, self.joint_lo, self.joint_hi)

    def tick(self, robot: Robot) -> None:
        dt = robot.control_period_s
        if self.mode == "joints":
            step = self.config.max_joint_speed_radps * dt
            self.q_cmd_rad = self.q_cmd_rad + np.clip(self.q_goal_rad - self.q_cmd_rad, -step, step)
            robot.servo_joints(self.q_cmd_rad)
            return
        measured = robot.tool_pose()
        if (np.linalg.norm(np.subtract(self.pose.position_m, measured.position_m)) > MAX_LAG_M
                or rotation_angle_rad(self.pose.rotation, measured.rotation) > MAX_LAG_RAD):
            self.pose = measured  # held back: command from where the tool is, not from where it was sent
        c = self.config
        position = np.clip(np.asarray(self.pose.position_m) + self.velocity[:3] * dt, c.workspace_low_m, c.workspace_high_m)
        quat = np.asarray(self.pose.quat_wxyz)
        w = self.velocity[3:]
        angle = float(np.linalg.norm(w)) * dt
        if angle > 0:
            quat = quat_normalize(quat_multiply(axis_angle_to_quat(w, angle), quat))  # a world-frame rotation
        self.pose = Pose(position_m=tuple(position), quat_wxyz=tuple(quat))
        robot.track_tool(self.pose)

    def _layout(self) -> str:
        arm = ("linear x, y, z and angular x, y, z in [-1, 1]" if self.mode == "twist"
               else f"{len(self.home_rad)} joint targets in [-1, 1] around home")
        return f"{arm}, then the closure in [0, 1]"


__all__ = ["Actuator"]
