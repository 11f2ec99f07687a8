"""Straight-line tool motions tracked through IK and the arm's computed-torque joint servo."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.ik import SiteIK
from handoverkit.control.planning import JointTrajectory
from handoverkit.control.robots.base import Robot
from handoverkit.core.geometry import Pose, matrix_to_quat, quat_to_matrix


def min_jerk(s: float) -> float:
    """Minimum-jerk time scaling: 0 -> 1 with zero velocity and acceleration at both ends."""
    s = float(np.clip(s, 0.0, 1.0))
    return 10 * s**3 - 15 * s**4 + 6 * s**5


class PoseLine:
    """The straight tool line from `a` to `b` (positions interpolated, orientations slerped),
    with what does not depend on the fraction worked out once: a move evaluates its line every
    control period. `at(s)` is `interpolate_pose(a, b, s)` to the last bit."""

    def __init__(self, a: Pose, b: Pose) -> None:
        self.a, self.b = a, b
        self._pa, self._pb = np.array(a.position_m), np.array(b.position_m)
        Ra = a.rotation
        qa, qb = matrix_to_quat(Ra), matrix_to_quat(b.rotation)
        if np.dot(qa, qb) < 0:
            qb = -qb
        self._qa, self._qb = qa, qb
        self._theta = np.arccos(np.clip(np.dot(qa, qb), -1.0, 1.0))
        self._sin_theta = np.sin(self._theta)
        self._quat_a = tuple(matrix_to_quat(Ra))  # the orientation when the two barely differ

    def at(self, s: float) -> Pose:
        p = (1 - s) * self._pa + s * self._pb
        if self._theta < 1e-6:
            return Pose(position_m=tuple(p), quat_wxyz=self._quat_a)
        theta = self._theta
        q = (np.sin((1 - s) * theta) * self._qa + np.sin(s * theta) * self._qb) / self._sin_theta
        return Pose(position_m=tuple(p), quat_wxyz=tuple(matrix_to_quat(quat_to_matrix(q))))


def interpolate_pose(a: Pose, b: Pose, s: float) -> Pose:
    return PoseLine(a, b).at(s)


@dataclass(frozen=True)
class CartesianMove:
    """A tool move from `start` to `goal` in `duration_s`, evaluated at any time since `t0_s`."""

    start: Pose
    goal: Pose
    t0_s: float
    duration_s: float
    _line: PoseLine | None = field(default=None, init=False, repr=False, compare=False)

    def pose_at(self, t_s: float) -> Pose:
        line = self._line
        if line is None:  # worked out once: a move is evaluated every control period
            line = PoseLine(self.start, self.goal)
            object.__setattr__(self, "_line", line)
        return line.at(min_jerk((t_s - self.t0_s) / self.duration_s))

    def done(self, t_s: float) -> bool:
        return t_s - self.t0_s >= self.duration_s


@dataclass
class JointMove:
    """A joint-space move along a time-parameterised path (a planned, collision-checked one where
    the robot can plan): for large turns of the tool, which a straight Cartesian line may not pass
    within the joint limits."""

    trajectory: JointTrajectory
    t0_s: float
    goal: Pose  # the tool pose at the path's end

    @property
    def goal_rad(self) -> NDArray[np.float64]:
        return cast(NDArray[np.float64], self.trajectory.waypoints_rad[-1])

    @property
    def duration_s(self) -> float:
        return self.trajectory.duration_s

    def q_at(self, t_s: float) -> NDArray[np.float64]:
        return self.trajectory.sample(t_s - self.t0_s)[0]

    def done(self, t_s: float) -> bool:
        return t_s - self.t0_s >= self.trajectory.duration_s


@dataclass(frozen=True)
class JointTour:
    """A minimum-jerk joint move from `q0_rad` to `q1_rad` in `duration_s`, then `settle_s` at rest:
    a wrist camera's move from one view to the next (the strategy looks once it has settled)."""

    q0_rad: NDArray[np.float64]
    q1_rad: NDArray[np.float64]
    t0_s: float
    duration_s: float
    settle_s: float = 0.0

    def q_at(self, t_s: float) -> NDArray[np.float64]:
        return cast(NDArray[np.float64], self.q0_rad + (self.q1_rad - self.q0_rad) * min_jerk((t_s - self.t0_s) / self.duration_s))

    def settled(self, t_s: float) -> bool:
        return t_s - self.t0_s >= self.duration_s + self.settle_s


def line_followable(robot: Robot, start: Pose, goal: Pose, q_rad: NDArray[np.float64], steps: int = 12) -> bool:
    """Whether IK, seeded step by step as the tool tracker is, follows the straight tool line from
    `start` to `goal` without a jump (at most 0.6 rad in any joint per step)."""
    q = q_rad
    for k in range(1, steps + 1):
        ik = robot.solve_ik(interpolate_pose(start, goal, k / steps), q)
        if not ik.converged or float(np.abs(ik.q_rad - q).max()) > 0.6:
            return False
        q = ik.q_rad
    return True


MIN_JERK_PEAK_RATIO = 1.875  # a minimum-jerk move's peak speed over its mean speed (15/8)


def duration_for(a: Pose, b: Pose, speed_mps: float, angular_speed_rps: float = 1.2, minimum_s: float = 0.3) -> float:
    """The duration of a minimum-jerk move from a to b whose peak speeds are `speed_mps` and `angular_speed_rps`."""
    dist = float(np.linalg.norm(np.subtract(a.position_m, b.position_m)))
    angle = float(np.arccos(np.clip((np.trace(a.rotation.T @ b.rotation) - 1) / 2, -1, 1)))
    return max(minimum_s, MIN_JERK_PEAK_RATIO * dist / speed_mps, MIN_JERK_PEAK_RATIO * angle / angular_speed_rps)


class ToolTracker:
    """Turns tool poses into joint targets step by step, seeding IK with the last solution."""

    def __init__(self, ik: SiteIK, q0: NDArray[np.float64]) -> None:
        self.ik = ik
        self.q = np.array(q0, float)

    def target(self, pose: Pose, qpos_full: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool]:
        res = self.ik.solve(pose, self.q, qpos_full, max_iters=20, tol_pos_m=5e-4, tol_rot_rad=5e-3)
        # Keep the best effort even when not converged: the next step starts closer.
        self.q = res.q_rad
        return self.q, res.position_error_m < 0.01 and res.rotation_error_rad < 0.1
