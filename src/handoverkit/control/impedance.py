"""Cartesian impedance control in joint torques, and guarded moves that stop on force.

    tau = J^T (K e - D v) + N^T tau_posture + gravity and Coriolis compensation

with e the pose error of the tool frame (position, and rotation vector), v its twist, K and D
diagonal in the TOOL frame (so "compliant along the tool z axis, stiff in the others", as the
soft-handover seed descends onto the palm, is one line of configuration), D set for a damping
ratio from the task-space inertia, and a posture torque projected into the dynamically
consistent null space so that it cannot move the tool. Works on any arm of the scene through
its joint torque motors; the same law runs on a real torque-controlled arm (Franka's FCI).
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import ImpedanceGains
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, quat_multiply


def compliant_z(z_stiffness_n_per_m: float = 200.0, stiff_n_per_m: float = 2000.0) -> ImpedanceGains:
    """The soft-handover seed's setting: compliant along the tool z axis, stiff elsewhere."""
    return ImpedanceGains(stiffness=(stiff_n_per_m, stiff_n_per_m, z_stiffness_n_per_m, 150.0, 150.0, 150.0))


def _rotation_vector(q_target: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    e = quat_multiply(q_target, np.array([q[0], -q[1], -q[2], -q[3]]))
    if e[0] < 0:
        e = -e
    s = np.linalg.norm(e[1:])
    return np.zeros(3) if s < 1e-12 else 2 * np.arctan2(s, e[0]) * e[1:] / s


class CartesianImpedance:
    """Computes and applies the arm torques for a tool-pose target, one physics step at a time."""

    def __init__(self, model: mujoco.MjModel, site_id: int, arm_dofs: NDArray[np.intp], arm_actuators: NDArray[np.intp],
                 config: ImpedanceGains = ImpedanceGains()) -> None:
        self.model, self.site, self.dofs, self.actuators = model, site_id, np.asarray(arm_dofs), np.asarray(arm_actuators)
        self.config = config
        self.K = np.array(config.stiffness, float)
        self.posture_rad: NDArray[np.float64] | None = None
        self.last_wrench_tool = np.zeros(6)

    def set_config(self, config: ImpedanceGains) -> None:
        self.config, self.K = config, np.array(config.stiffness, float)

    def torques(self, data: mujoco.MjData, target: Pose) -> NDArray[np.float64]:
        m, d, dofs = self.model, data, self.dofs
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, self.site)
        J = np.vstack([jp[:, dofs], jr[:, dofs]])
        R = d.site_xmat[self.site].reshape(3, 3)
        q_site = np.zeros(4)
        mujoco.mju_mat2Quat(q_site, d.site_xmat[self.site])
        e_world = np.concatenate([np.asarray(target.position_m) - d.site_xpos[self.site],
                                  _rotation_vector(np.asarray(target.quat_wxyz), q_site)])
        v_world = J @ d.qvel[dofs]
        # Errors and velocities in the tool frame, where K and D are diagonal.
        Rb = np.kron(np.eye(2), R)
        e_tool, v_tool = Rb.T @ e_world, Rb.T @ v_world
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        Ma = M[np.ix_(dofs, dofs)]
        Minv = np.linalg.inv(Ma)
        Lam_world = np.linalg.inv(J @ Minv @ J.T + 1e-6 * np.eye(6))
        Lam_tool = np.diag(Rb.T @ Lam_world @ Rb).clip(min=1e-3)
        D = 2 * self.config.damping_ratio * np.sqrt(self.K * Lam_tool)
        spring = self.K * e_tool
        # Cap the spring so that a distant target pulls, never rams.
        f, t = spring[:3], spring[3:]
        if np.linalg.norm(f) > self.config.max_force_n:
            f = f * self.config.max_force_n / np.linalg.norm(f)
        if np.linalg.norm(t) > self.config.max_torque_nm:
            t = t * self.config.max_torque_nm / np.linalg.norm(t)
        w_tool = np.concatenate([f, t]) - D * v_tool
        self.last_wrench_tool = w_tool
        tau = J.T @ (Rb @ w_tool) + d.qfrc_bias[dofs]
        if self.posture_rad is not None:
            q = d.qpos[[m.jnt_qposadr[m.dof_jntid[i]] for i in dofs]]
            tau_0 = self.config.posture_stiffness * (self.posture_rad - q) - 2 * np.sqrt(self.config.posture_stiffness) * d.qvel[dofs]
            J_dyn_inv = Minv @ J.T @ Lam_world
            N = np.eye(len(dofs)) - J.T @ J_dyn_inv.T
            tau = tau + N @ tau_0
        torques: NDArray[np.float64] = tau
        return torques

    def apply(self, data: mujoco.MjData, target: Pose) -> None:
        tau = self.torques(data, target)
        lo, hi = self.model.actuator_ctrlrange[self.actuators].T
        data.ctrl[self.actuators] = np.clip(tau, lo, hi)


class GuardStatus(str, Enum):
    MOVING = "moving"
    FORCE_REACHED = "force_reached"
    TARGET_REACHED = "target_reached"


@dataclass
class GuardedMove:
    """Move the target along a direction until the measured force opposing it passes a threshold
    or the end point is reached; the target then stays where it was when the guard fired.

    `force_along_n` is the contact force measured against the motion (for example minus the
    tared wrist force along the tool z axis); the caller measures it, so the same guard runs on
    a simulated and a real sensor.
    """

    start: Pose
    direction: NDArray[np.float64]  # unit vector, world frame
    distance_m: float
    speed_mps: float
    threshold_n: float
    t0_s: float
    status: GuardStatus = GuardStatus.MOVING
    stopped_at_m: float | None = None

    def __post_init__(self) -> None:
        n = np.linalg.norm(self.direction)
        if n < 1e-9:
            raise ConfigError("a guarded move needs a non-zero direction")
        self.direction = np.asarray(self.direction, float) / n
        if self.speed_mps <= 0 or self.distance_m <= 0 or self.threshold_n <= 0:
            raise ConfigError("speed_mps, distance_m and threshold_n must be positive")

    def target(self, t_s: float, force_along_n: float) -> Pose:
        if self.status is GuardStatus.MOVING:
            s = min(self.distance_m, self.speed_mps * max(0.0, t_s - self.t0_s))
            if force_along_n >= self.threshold_n:
                self.status, self.stopped_at_m = GuardStatus.FORCE_REACHED, s
            elif s >= self.distance_m:
                self.status, self.stopped_at_m = GuardStatus.TARGET_REACHED, s
        else:
            s = cast(float, self.stopped_at_m)  # set when the guard fired
        p = np.asarray(self.start.position_m) + self.direction * s
        return Pose(position_m=tuple(p), quat_wxyz=self.start.quat_wxyz)
