"""The Franka Emika Panda's kinematics from Franka's published kinematic parameters (modified,
Craig-convention Denavit-Hartenberg), in NumPy only: what the Franka driver and a bag's tool pose
need, with no simulator and no MuJoCo model. The tool is the flange times F_T_EE (the end-effector
frame set in Desk), so `forward` gives the O_T_EE that libfranka reports."""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution
from handoverkit.core.geometry import Pose, matrix_to_quat, rotation_error_vec

# (a_{i-1} m, d_i m, alpha_{i-1} rad) of joints 1-7, then the flange
DH = ((0.0, 0.333, 0.0), (0.0, 0.0, -math.pi / 2), (0.0, 0.316, math.pi / 2), (0.0825, 0.0, math.pi / 2),
      (-0.0825, 0.384, -math.pi / 2), (0.0, 0.0, math.pi / 2), (0.088, 0.0, math.pi / 2))
FLANGE_Z_M = 0.107  # link7 to flange F
LOWER_RAD = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
UPPER_RAD = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
HOME_RAD = np.array([0.0, -0.6, 0.0, -2.3, 0.0, 1.7, 0.785])  # the ready pose: tool down
# The Franka Hand's TCP, Desk's default F_T_EE: 0.1034 m past the flange, turned -45 deg about its z.
HAND_F_T_EE = np.array([[math.sqrt(0.5), math.sqrt(0.5), 0, 0], [-math.sqrt(0.5), math.sqrt(0.5), 0, 0],
                        [0, 0, 1, 0.1034], [0, 0, 0, 1]])
MAX_STEP_RAD = 0.3  # an IK step's largest joint change: the solver follows the nearest branch


def _link(a: float, d: float, alpha: float, theta: float) -> NDArray[np.float64]:
    """RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0.0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca],
                     [0.0, 0.0, 0.0, 1.0]])


class PandaKinematics:
    """Forward and inverse kinematics of the Panda, base frame; `F_T_EE` the tool on the flange."""

    def __init__(self, F_T_EE: NDArray[np.float64] = HAND_F_T_EE) -> None:
        flange = np.eye(4)
        flange[2, 3] = FLANGE_Z_M
        self._tool = flange @ np.asarray(F_T_EE, dtype=float)
        self.lower_rad, self.upper_rad, self.home_rad = LOWER_RAD.copy(), UPPER_RAD.copy(), HOME_RAD.copy()

    def _frames(self, q_rad: NDArray[np.float64]) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
        """Each joint's frame (its z the joint axis) and the tool's, base frame."""
        T, frames = np.eye(4), []
        for (a, d, alpha), q in zip(DH, np.asarray(q_rad, dtype=float)):
            T = T @ _link(a, d, alpha, float(q))
            frames.append(T)
        return frames, T @ self._tool

    def forward(self, q_rad: NDArray[np.float64]) -> Pose:
        return Pose.from_matrix(self._frames(q_rad)[1])

    def solve(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3,
              tol_rot_rad: float = 1e-2, damping: float = 1e-2) -> IKSolution:
        """Damped least squares on the geometric Jacobian, within the joint limits, from `q_seed_rad`."""
        q = np.clip(np.asarray(q_seed_rad, dtype=float), self.lower_rad, self.upper_rad)
        target_p, target_q = np.asarray(pose.position_m, dtype=float), np.asarray(pose.quat_wxyz, dtype=float)
        pos_err = rot_err = float("inf")
        for _ in range(max_iters):
            frames, tool = self._frames(q)
            ep = target_p - tool[:3, 3]
            er = rotation_error_vec(target_q, matrix_to_quat(tool[:3, :3]))
            pos_err, rot_err = float(np.linalg.norm(ep)), float(np.linalg.norm(er))
            if pos_err < tol_pos_m and rot_err < tol_rot_rad:
                return IKSolution(q_rad=q, position_error_m=pos_err, rotation_error_rad=rot_err, converged=True)
            J = np.empty((6, 7))
            for i, F in enumerate(frames):
                z = F[:3, 2]
                J[:3, i] = np.cross(z, tool[:3, 3] - F[:3, 3])
                J[3:, i] = z
            dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), np.concatenate([ep, er]))
            step = float(np.linalg.norm(dq))
            if step > MAX_STEP_RAD:
                dq *= MAX_STEP_RAD / step
            q = np.clip(q + dq, self.lower_rad, self.upper_rad)
        return IKSolution(q_rad=q, position_error_m=pos_err, rotation_error_rad=rot_err, converged=False)


__all__ = ["DH", "FLANGE_Z_M", "HAND_F_T_EE", "HOME_RAD", "LOWER_RAD", "PandaKinematics", "UPPER_RAD"]
