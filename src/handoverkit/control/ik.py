"""Damped least-squares inverse kinematics of a site on the MuJoCo model, within joint limits."""
from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution
from handoverkit.core.geometry import Pose, rotation_error_vec


class SiteIK:
    """IK for one site over a chosen set of joints; other joints stay as they are in `data`."""

    def __init__(self, model: mujoco.MjModel, site_id: int, joint_ids: list[int]) -> None:
        self.model = model
        self.site_id = site_id
        self.qadr = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.dofs = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self.lo, self.hi = model.jnt_range[joint_ids].T
        self._d = mujoco.MjData(model)
        self._jp, self._jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))

    def solve(self, target: Pose, q_init: NDArray[np.float64], qpos_full: NDArray[np.float64] | None = None, *,
              max_iters: int = 150, tol_pos_m: float = 1e-3, tol_rot_rad: float = 1e-2,
              damping: float = 1e-2, position_only: bool = False) -> IKSolution:
        # Called every control period by the tool tracker: the Jacobian's buffers are reused and
        # the centre-of-mass pass runs only when a step is taken. The arithmetic is the one of a
        # plain damped least-squares step, so that episodes come out the same to the last bit.
        m, d = self.model, self._d
        if qpos_full is not None:
            d.qpos[:] = qpos_full
        q = np.clip(np.asarray(q_init, float).copy(), self.lo, self.hi)
        rows = 3 if position_only else 6
        # column-major, as NumPy lays out `jp[:, dofs]`: BLAS rounds the products by layout
        jp, jr, J = self._jp, self._jr, np.empty((len(self.dofs), rows)).T
        reg = damping * np.eye(rows)
        target_p, target_q = np.array(target.position_m), np.array(target.quat_wxyz)
        site_q = np.zeros(4)
        pos_err = rot_err = float("inf")
        for _ in range(max_iters):
            d.qpos[self.qadr] = q
            mujoco.mj_kinematics(m, d)
            ep = target_p - d.site_xpos[self.site_id]
            mujoco.mju_mat2Quat(site_q, d.site_xmat[self.site_id])
            er = np.zeros(3) if position_only else rotation_error_vec(target_q, site_q)
            pos_err, rot_err = math.sqrt(ep.dot(ep)), math.sqrt(er.dot(er))  # np.linalg.norm's own sums
            if pos_err < tol_pos_m and rot_err < tol_rot_rad:
                return IKSolution(q_rad=q, position_error_m=pos_err, rotation_error_rad=rot_err, converged=True)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, jp, jr, self.site_id)
            J[:3] = jp[:, self.dofs]
            if not position_only:
                J[3:] = jr[:, self.dofs]
            e = ep if position_only else np.concatenate([ep, er])
            dq = J.T @ np.linalg.solve(J @ J.T + reg, e)
            step = math.sqrt(dq.dot(dq))
            if step > 0.3:  # keep steps small so the solver follows the nearest branch
                dq *= 0.3 / step
            q = np.minimum(np.maximum(q + dq, self.lo), self.hi)  # np.clip's result, without its dispatch
        return IKSolution(q_rad=q, position_error_m=pos_err, rotation_error_rad=rot_err, converged=False)
