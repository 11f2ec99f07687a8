"""`FakeRobot`: a kinematic stand-in for the `Robot` interface, for fast tests. No physics.

A fake, not a simulator: nothing moves unless it is commanded, and every command takes effect
exactly and at once. `track_tool` (and `set_impedance`) put the tool at the pose asked for when
it lies within `reach_m` of the base; `servo_joints` sets the joints; the joints and the tool pose
are independent (there is no forward kinematics). `solve_ik` converges within the reach and
returns the seed. The hand goes to the last commanded closure at once, or stops at
`held_closure` while the scripted `holding` is true (an object between the fingers), so that hold
sensing (control/sensing.py) reads a hand stalled short of its free-air closure.

What a test scripts: `contact_force` (N; a value or a function of time), `wrist_force` (the raw
wrist force, N, world frame; a 3-vector or a function of time), `holding` (a flag or a function
of time) and the cameras. What it records: every command as (time, method, args) in `commands`
(`stop` and `yield_to_contact` included) and every indicator shown as (time, indicator).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, TypeAlias, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from handoverkit.control.robots.base import IKSolution, ImpedanceGains, Indicator, Robot, Wrench, named_camera
from handoverkit.core.effector import EffectorCommand, EffectorInfo, EffectorKind, EffectorState, Grip, SetClosure
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose
from handoverkit.sensors.base import CameraSource

T = TypeVar("T")
Scripted: TypeAlias = T | Callable[[float], T]  # a value, or a function of the robot's time (s)

CONTROL_PERIOD_S = 0.002  # SimRobot's period: the scenes' physics step
HOME_JOINTS_RAD = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)  # 7 joints, a Panda-like home
JOINT_LIMIT_RAD = 2.9
# The tool at home: 0.4 m in front of the base and 0.4 m up, pointing down (tool z along -world z).
HOME_TOOL_POSE = Pose(position_m=(0.4, 0.0, 0.4), quat_wxyz=(0.0, 1.0, 0.0, 0.0))
FINGER_JOINTS = 5  # the hand kinds report this many finger joints
FINGER_CLOSED_RAD = 1.5  # a finger joint's angle at closure 1
EFFECTORS = {
    EffectorKind.PARALLEL_JAW: EffectorInfo(name="fake-jaw", kind=EffectorKind.PARALLEL_JAW, max_aperture_m=0.08),
    EffectorKind.SOFT: EffectorInfo(name="fake-soft-hand", kind=EffectorKind.SOFT, max_aperture_m=0.12),
    EffectorKind.DEXTEROUS: EffectorInfo(name="fake-dexterous-hand", kind=EffectorKind.DEXTEROUS, max_aperture_m=0.12),
}


def _now(value: Scripted[T], t_s: float) -> T:
    return value(t_s) if callable(value) else value


class FakeRobot(Robot):
    """A kinematic fake robot for tests, no physics: instant tracking, scripted sensors, a record of commands."""

    def __init__(self, *, kind: EffectorKind = EffectorKind.PARALLEL_JAW, control_period_s: float = CONTROL_PERIOD_S,
                 tool_pose: Pose = HOME_TOOL_POSE, base_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 reach_m: float = 0.85, cameras: Mapping[str, CameraSource] | None = None, name: str = "fake") -> None:
        if not control_period_s > 0 or not reach_m > 0:
            raise ConfigError(f"control_period_s and reach_m must be positive, got {control_period_s}, {reach_m}")
        self.name = name
        self.effector = EFFECTORS[kind]
        self.reach_m = reach_m
        self._period_s = control_period_s
        self._base = Pose(position_m=base_position_m)
        self._cameras = dict(cameras or {})
        self.ticks = 0
        self._tool = tool_pose
        self._q = np.array(HOME_JOINTS_RAD)
        self._tare = np.zeros(3)
        self._command = 0.0  # the closure last commanded
        self.mode = "servo"  # "servo" (joints or tool), "impedance", "yield"
        self.closed = False
        # ---- scripted by the test ----
        self.contact_force: Scripted[float] = 0.0
        self.wrist_force: Scripted[ArrayLike] = (0.0, 0.0, 0.0)
        self.holding: Scripted[bool] = False
        self.held_closure = 0.6  # where an object stops the closing hand (0 open, 1 closed in free air)
        # ---- recorded ----
        self.commands: list[tuple[float, str, tuple[Any, ...]]] = []
        self.indicators: list[tuple[float, Indicator]] = []

    def _record(self, method: str, *args: Any) -> None:
        self.commands.append((self.time_s, method, args))

    def calls(self, method: str) -> list[tuple[float, tuple[Any, ...]]]:
        """The recorded calls of one method, as (time, args)."""
        return [(t, args) for t, m, args in self.commands if m == method]

    # ---- clock -----------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.ticks * self._period_s

    @property
    def control_period_s(self) -> float:
        return self._period_s

    def tick(self) -> None:
        self.ticks += 1

    # ---- sensing ---------------------------------------------------------------------------------
    def camera_names(self) -> tuple[str, ...]:
        return tuple(self._cameras)

    def camera(self, name: str) -> CameraSource:
        return named_camera(self._cameras, name)

    def joint_positions_rad(self) -> NDArray[np.float64]:
        return self._q.copy()

    def tool_pose(self) -> Pose:
        return self._tool

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        force = np.asarray(_now(self.wrist_force, self.time_s), dtype=float)
        if force.shape != (3,):
            raise ConfigError(f"the scripted wrist force must be a 3-vector, got shape {force.shape}")
        return force

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self._tare = np.asarray(force_n, dtype=float).copy()
        self._record("set_wrist_tare", self._tare.copy())

    @property
    def tare_n(self) -> NDArray[np.float64]:
        return self._tare.copy()

    def wrist_wrench(self) -> Wrench:
        return Wrench(force_n=self.raw_wrist_force_n() - self._tare, torque_nm=np.zeros(3))

    def contact_force_n(self) -> float:
        return float(_now(self.contact_force, self.time_s))

    def effector_state(self) -> EffectorState:
        closure = self._command
        if _now(self.holding, self.time_s):
            closure = min(closure, self.held_closure)
        if self.effector.kind is EffectorKind.PARALLEL_JAW:
            return EffectorState(command=self._command, closure=closure,
                                 jaw_width_m=self.effector.max_aperture_m * (1.0 - closure))
        return EffectorState(command=self._command, closure=closure,
                             joint_positions_rad=(closure * FINGER_CLOSED_RAD,) * FINGER_JOINTS,
                             joint_closures=(closure,) * FINGER_JOINTS)

    # ---- kinematics --------------------------------------------------------------------------------
    def base_pose(self) -> Pose:
        return self._base

    @property
    def home_joints_rad(self) -> NDArray[np.float64]:
        return np.array(HOME_JOINTS_RAD)

    @property
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = len(HOME_JOINTS_RAD)
        return np.full(n, -JOINT_LIMIT_RAD), np.full(n, JOINT_LIMIT_RAD)

    def _beyond_reach_m(self, pose: Pose) -> float:
        """How far the pose lies beyond the reach sphere around the base (0 within it)."""
        return max(0.0, float(np.linalg.norm(np.subtract(pose.position_m, self._base.position_m))) - self.reach_m)

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300,
                 tol_pos_m: float = 1e-3) -> IKSolution:
        lo, hi = self.joint_limits_rad
        error = self._beyond_reach_m(pose)
        return IKSolution(q_rad=np.clip(np.asarray(q_seed_rad, dtype=float), lo, hi), position_error_m=error,
                          rotation_error_rad=0.0, converged=error <= tol_pos_m)

    # ---- commands ----------------------------------------------------------------------------------
    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> NDArray[np.float64]:
        self._record("plan_joint_path", np.asarray(q_goal_rad, dtype=float).copy())
        return np.array([self.joint_positions_rad(), np.asarray(q_goal_rad, dtype=float)])

    def command_effector(self, command: EffectorCommand) -> None:
        self._record("command_effector", command)
        if isinstance(command, SetClosure):
            self._command = command.closure
        elif isinstance(command, Grip) and self.effector.kind is EffectorKind.PARALLEL_JAW:
            self._command = float(np.clip(1.0 - command.width_m / self.effector.max_aperture_m, 0.0, 1.0))
        else:
            raise ConfigError(f"the fake {self.effector.kind.value} takes SetClosure"
                              f"{' and Grip' if self.effector.kind is EffectorKind.PARALLEL_JAW else ''}, got {command!r}")

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        self._q = np.asarray(q_rad, dtype=float).copy()
        self.mode = "servo"
        self._record("servo_joints", self._q.copy())

    def _move_tool(self, pose: Pose) -> bool:
        """The tool at `pose` at once; beyond the reach, at the nearest point of the reach sphere."""
        beyond = self._beyond_reach_m(pose)
        if beyond > 0:
            p, b = np.asarray(pose.position_m), np.asarray(self._base.position_m)
            pose = Pose(position_m=tuple(b + (p - b) * self.reach_m / (self.reach_m + beyond)), quat_wxyz=pose.quat_wxyz)
        self._tool = pose
        return beyond == 0

    def track_tool(self, pose: Pose) -> bool:
        self._record("track_tool", pose)
        self.mode = "servo"
        return self._move_tool(pose)

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        self._record("set_impedance", target, gains)
        self.mode = "impedance"
        self._move_tool(target)

    def yield_to_contact(self) -> None:
        self._record("yield_to_contact")
        self.mode = "yield"

    def stop(self) -> None:
        self._record("stop")
        self.mode = "servo"

    def show(self, indicator: Indicator) -> None:
        self.indicators.append((self.time_s, indicator))

    def close(self) -> None:
        for camera in self._cameras.values():
            camera.close()
        self.closed = True


__all__ = ["FakeRobot"]
