"""The robot boundary: everything a pipeline may know about and do to a robot.

A pipeline is handed a `Robot` and nothing else: cameras, joint state, the tool pose, the tared
wrist wrench, the hand's state and commands, joint and tool motions, a Cartesian impedance
target, stop, and a clock. `SimRobot` implements it over MuJoCo, `FrankaRobot` and `URRobot` over
their vendors' libraries, `RecordedRobot` by replaying a recording. What a real robot cannot know
(whether the giver let go, whether the hand holds the object) is not here: a pipeline estimates it
from these sensors (`control/sensing.py`), and only the benchmark's judge reads simulator truth.

Frames: every pose and force is in the robot's world frame (the arm's base frame for a real
arm, as calibrated in its robot file). Quaternions are (w, x, y, z) as everywhere in handoverkit.

A control loop calls the motion commands at most once per `tick()`; `tick()` advances one
control period (the simulator steps its physics; a real driver waits for the next period).
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.effector import EffectorCommand, EffectorInfo, EffectorState
from handoverkit.core.errors import ConfigError, SensorError, UnknownNameError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.base import CameraSource


@dataclass(frozen=True, kw_only=True)
class Wrench:
    """Force (N) and torque (N m) at the wrist sensor, expressed in the world frame, tared."""

    force_n: NDArray[np.float64]
    torque_nm: NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class IKSolution:
    q_rad: NDArray[np.float64]
    position_error_m: float
    rotation_error_rad: float
    converged: bool


@dataclass(frozen=True, kw_only=True)
class ImpedanceGains:
    """Cartesian impedance: stiffness per TOOL axis, translation x, y, z (N/m) and rotation about x, y, z (N m/rad)."""

    stiffness: tuple[float, float, float, float, float, float] = (1500.0, 1500.0, 1500.0, 100.0, 100.0, 100.0)
    damping_ratio: float = 1.0
    posture_stiffness: float = 10.0  # N m/rad toward the posture, in the null space only
    max_force_n: float = 60.0  # the spring's force is capped: a far target never means a hard push
    max_torque_nm: float = 10.0

    def __post_init__(self) -> None:
        if len(self.stiffness) != 6 or any(not (0 <= k <= 1e5) for k in self.stiffness):
            raise ConfigError(f"stiffness must be six values in [0, 1e5], got {self.stiffness}")
        if not 0.1 <= self.damping_ratio <= 3.0:
            raise ConfigError(f"damping_ratio must be in [0.1, 3], got {self.damping_ratio}")
        if self.max_force_n <= 0 or self.max_torque_nm <= 0:
            raise ConfigError("max_force_n and max_torque_nm must be positive")


@dataclass(frozen=True, kw_only=True)
class HandoverTask:
    """What the robot is asked to do, from the scene or the robot file, not from its sensors."""

    goal_position_m: tuple[float, float, float]  # world: where a taken object is brought
    goal_radius_m: float
    contact_force_limit_n: float  # force on the person the robot must never exceed


class Indicator(str, Enum):
    """What the person is shown (a light, a screen, a sound)."""

    READY = "ready"  # waiting for an object to be offered
    MOVING = "moving"
    WAITING_FOR_HUMAN = "waiting_for_human"  # holding on: let go now
    STOPPED = "stopped"


class PeriodClock:
    """Wall-clock time since start and the wait to the next control period, for real-arm drivers.
    A period that overran starts the next one now instead of trying to catch up."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._t0 = self._next = time.monotonic()

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self._t0

    def wait(self) -> None:
        now = time.monotonic()
        self._next = max(self._next + self.period_s, now)
        time.sleep(self._next - now)


def named_camera(cameras: Mapping[str, CameraSource], name: str) -> CameraSource:
    """`cameras[name]`, or the UnknownNameError `Robot.camera` promises, listing the names there are."""
    if name not in cameras:
        raise UnknownNameError("camera", name, cameras)
    return cameras[name]


class Robot(ABC):
    """One arm with one hand, its cameras and its wrist force/torque sensor."""

    name: str
    effector: EffectorInfo

    # ---- clock -------------------------------------------------------------------------------
    @property
    @abstractmethod
    def time_s(self) -> float:
        """Seconds since the robot was started (simulated time in simulation)."""

    @property
    @abstractmethod
    def control_period_s(self) -> float: ...

    @abstractmethod
    def tick(self) -> None:
        """Advance one control period, executing the last motion and hand commands."""

    # ---- sensing -------------------------------------------------------------------------------
    @abstractmethod
    def camera_names(self) -> tuple[str, ...]: ...

    @abstractmethod
    def camera(self, name: str) -> CameraSource:
        """The named RGB-D source; unknown names raise UnknownNameError listing the others."""

    def has_laser(self) -> bool:
        """Whether the robot has a 2D laser scanner (robot-to-human pipelines find the receiver with it)."""
        return False

    def laser_scan(self) -> LaserScan:
        """One sweep of the robot's 2D laser scanner, in the world frame's horizontal plane."""
        raise SensorError(f"robot {self.name!r} has no laser scanner; robot-to-human pipelines need one "
                          "(a scene with a receiver has it in simulation)")

    @abstractmethod
    def joint_positions_rad(self) -> NDArray[np.float64]: ...

    @abstractmethod
    def tool_pose(self) -> Pose:
        """The tool centre point in the world: z out of the hand along the approach."""

    @abstractmethod
    def wrist_wrench(self) -> Wrench:
        """The wrist F/T reading minus the tare (`set_wrist_tare`), in the world frame."""

    @abstractmethod
    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        """The wrist force without tare, world frame: what `set_wrist_tare` is averaged from."""

    @abstractmethod
    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None: ...

    @abstractmethod
    def contact_force_n(self) -> float:
        """Magnitude of the estimated external contact force on the arm and hand, excluding the
        hand's own grip on the object: what the safety monitor compares with the limit."""

    @abstractmethod
    def effector_state(self) -> EffectorState: ...

    # ---- kinematics ------------------------------------------------------------------------------
    def base_pose(self) -> Pose:
        """The arm's base in the frame tool poses are given in (identity: they are in the base frame)."""
        return Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0))

    @property
    @abstractmethod
    def home_joints_rad(self) -> NDArray[np.float64]: ...

    @property
    @abstractmethod
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

    @abstractmethod
    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300,
                 tol_pos_m: float = 1e-3) -> IKSolution:
        """Joints that put the tool at `pose`, from the robot's kinematic model, near the seed."""

    # ---- commands --------------------------------------------------------------------------------
    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> NDArray[np.float64]:
        """Joint waypoints (K x n, first row: where the arm is now, last: the goal) clear of the world
        and of people; PlanningError when none is found. A robot without a planning model moves
        along the straight joint line (this default)."""
        return np.array([self.joint_positions_rad(), np.asarray(q_goal_rad, dtype=float)])

    @abstractmethod
    def command_effector(self, command: EffectorCommand) -> None: ...

    @abstractmethod
    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        """Hold or move to these joint positions (position control)."""

    @abstractmethod
    def track_tool(self, pose: Pose) -> bool:
        """Move the tool toward `pose` this period (IK, warm-started, then position control).
        False when the pose could not be tracked closely (beyond reach, a joint limit)."""

    @abstractmethod
    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        """Cartesian impedance toward `target` (torque control), stiffness per tool axis."""

    @abstractmethod
    def yield_to_contact(self) -> None:
        """Compliant hold: compensate gravity and damp, so a push moves the arm at once."""

    @abstractmethod
    def stop(self) -> None:
        """Stop now where the arm is and hold there."""

    def show(self, indicator: Indicator) -> None:  # noqa: B027  (optional: a robot may have no indicator)
        """Show the person the robot's state; a robot without an indicator ignores it."""

    def close(self) -> None:  # noqa: B027  (optional hook)
        """Release the connection and the cameras; safe to call twice."""


class RealArmDriver(Robot):
    """What the real arms' drivers share: their time is the wall clock's since they started (a
    `PeriodClock` the driver keeps in `_clock`), and the wrist wrench is the arm's own estimate of
    the external wrench on the tool (`_measured_wrench`: force N, torque Nm, base frame) less a
    software tare on the force."""

    _clock: PeriodClock
    _tare: NDArray[np.float64]
    _mode: str | None  # the kind of command stream running on the arm, None when none runs

    @property
    def time_s(self) -> float:
        return self._clock.elapsed_s

    @property
    def control_period_s(self) -> float:
        return self._clock.period_s

    @abstractmethod
    def _measured_wrench(self) -> NDArray[np.float64]:
        """The six numbers the arm reports, before the tare."""

    def wrist_wrench(self) -> Wrench:
        w = self._measured_wrench()
        return Wrench(force_n=w[:3] - self._tare, torque_nm=w[3:])

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        return self._measured_wrench()[:3]

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self._tare = np.asarray(force_n, dtype=float).reshape(3).copy()

    def _enter(self, mode: str) -> None:
        """Switch the arm's command stream to `mode`, stopping another one first."""
        if self._mode not in (None, mode):
            self.stop()
        self._mode = mode

    @staticmethod
    def _joint_target(q_rad: NDArray[np.float64], n: int, arm: str) -> NDArray[np.float64]:
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (n,) or not np.all(np.isfinite(q)):
            raise ConfigError(f"a {arm} joint target is {n} finite angles, got {q.tolist()}")
        return q


__all__ = ["HandoverTask", "IKSolution", "ImpedanceGains", "Indicator", "PeriodClock", "RealArmDriver", "Robot", "Wrench", "named_camera"]
