"""A Robot that forwards every call to another one: the base of wrappers that watch a robot.

A wrapper (the recorder of `handoverkit episode --record`, the MCAP writer of `--mcap`) overrides
only what it watches (`tick`, `camera`, ...) and leaves the rest to this class, so that a method
added to `Robot` is forwarded in one place rather than in every wrapper.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution, ImpedanceGains, Indicator, Robot, Wrench
from handoverkit.core.effector import EffectorCommand, EffectorState
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.base import CameraSource


class PassThroughRobot(Robot):
    """`inner` behind the Robot interface, unchanged."""

    def __init__(self, inner: Robot) -> None:
        self.inner = inner
        self.name, self.effector = inner.name, inner.effector

    time_s = property(lambda self: self.inner.time_s)
    control_period_s = property(lambda self: self.inner.control_period_s)
    home_joints_rad = property(lambda self: self.inner.home_joints_rad)
    joint_limits_rad = property(lambda self: self.inner.joint_limits_rad)

    def tick(self) -> None:
        self.inner.tick()

    def camera_names(self) -> tuple[str, ...]:
        return self.inner.camera_names()

    def camera(self, name: str) -> CameraSource:
        return self.inner.camera(name)

    def has_laser(self) -> bool:
        return self.inner.has_laser()

    def laser_scan(self) -> LaserScan:
        return self.inner.laser_scan()

    def base_pose(self) -> Pose:
        return self.inner.base_pose()

    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> NDArray[np.float64]:
        return self.inner.plan_joint_path(q_goal_rad, time_budget_s=time_budget_s, algorithm=algorithm)

    def joint_positions_rad(self) -> NDArray[np.float64]:
        return self.inner.joint_positions_rad()

    def tool_pose(self) -> Pose:
        return self.inner.tool_pose()

    def wrist_wrench(self) -> Wrench:
        return self.inner.wrist_wrench()

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        return self.inner.raw_wrist_force_n()

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self.inner.set_wrist_tare(force_n)

    def contact_force_n(self) -> float:
        return self.inner.contact_force_n()

    def effector_state(self) -> EffectorState:
        return self.inner.effector_state()

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300,
                 tol_pos_m: float = 1e-3) -> IKSolution:
        return self.inner.solve_ik(pose, q_seed_rad, max_iters=max_iters, tol_pos_m=tol_pos_m)

    def command_effector(self, command: EffectorCommand) -> None:
        self.inner.command_effector(command)

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        self.inner.servo_joints(q_rad)

    def track_tool(self, pose: Pose) -> bool:
        return self.inner.track_tool(pose)

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        self.inner.set_impedance(target, gains, posture_rad)

    def yield_to_contact(self) -> None:
        self.inner.yield_to_contact()

    def stop(self) -> None:
        self.inner.stop()

    def show(self, indicator: Indicator) -> None:
        self.inner.show(indicator)

    def close(self) -> None:
        self.inner.close()


__all__ = ["PassThroughRobot"]
