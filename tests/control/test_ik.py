"""Inverse kinematics reaches tool poses of every arm within its joint limits."""
import mujoco
import numpy as np
import pytest

from handoverkit.control.ik import SiteIK
from handoverkit.core.geometry import Pose, matrix_to_quat
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim


@pytest.mark.parametrize("arm", ["panda", "ur5e", "iiwa7"])
def test_ik_reaches_poses_of_random_configurations_within_the_joint_limits(arm):
    world = SimWorld(build_scene(SceneConfig(arm=arm, object="golf-ball", cameras=())), seed=0)
    m = world.model
    ik = SiteIK(m, world.tcp_site, world.arm_joints)
    lo, hi = m.jnt_range[world.arm_joints].T
    rng = np.random.default_rng(1)
    scratch = mujoco.MjData(m)
    q_home = world.data.qpos[world.arm_qpos].copy()
    reached = 0
    for _ in range(15):
        # A pose the arm can certainly reach: forward kinematics of a configuration near home.
        q_true = np.clip(q_home + rng.uniform(-0.6, 0.6, len(q_home)), lo, hi)
        scratch.qpos[:] = world.data.qpos
        scratch.qpos[world.arm_qpos] = q_true
        mujoco.mj_kinematics(m, scratch)
        target = Pose(position_m=tuple(scratch.site_xpos[world.tcp_site]),
                      quat_wxyz=tuple(matrix_to_quat(scratch.site_xmat[world.tcp_site].reshape(3, 3))))
        for attempt in range(5):
            q0 = q_home if attempt == 0 else rng.uniform(lo, hi)
            res = ik.solve(target, q0, world.data.qpos, max_iters=300)
            assert np.all(res.q_rad >= lo - 1e-9) and np.all(res.q_rad <= hi + 1e-9)
            if res.converged:
                reached += 1
                break
    assert reached >= 14, f"{arm}: IK reached {reached} of 15 poses"


def _plain_dls(ik, target, q_init, qpos_full, max_iters, tol_pos_m, tol_rot_rad=1e-2, damping=1e-2):
    """The textbook damped least-squares loop the solver's buffers and skipped passes must match."""
    from handoverkit.core.geometry import rotation_error_vec

    m, d = ik.model, mujoco.MjData(ik.model)
    d.qpos[:] = qpos_full
    q = np.clip(np.asarray(q_init, float).copy(), ik.lo, ik.hi)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    site_q = np.zeros(4)
    for _ in range(max_iters):
        d.qpos[ik.qadr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        ep = np.array(target.position_m) - d.site_xpos[ik.site_id]
        mujoco.mju_mat2Quat(site_q, d.site_xmat[ik.site_id])
        er = rotation_error_vec(np.array(target.quat_wxyz), site_q)
        if np.linalg.norm(ep) < tol_pos_m and np.linalg.norm(er) < tol_rot_rad:
            return q, True
        mujoco.mj_jacSite(m, d, jp, jr, ik.site_id)
        J = np.vstack([jp[:, ik.dofs], jr[:, ik.dofs]])
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), np.concatenate([ep, er]))
        if np.linalg.norm(dq) > 0.3:
            dq *= 0.3 / np.linalg.norm(dq)
        q = np.clip(q + dq, ik.lo, ik.hi)
    return q, False


def test_ik_is_the_plain_damped_least_squares_step_to_the_last_bit():
    # Episodes must not change with the solver's speed-ups: the tracker runs it every period and
    # a last-bit difference grows into a different episode through the contacts.
    world = SimWorld(build_scene(SceneConfig(arm="panda", object="golf-ball", cameras=())), seed=0)
    ik = SiteIK(world.model, world.tcp_site, world.arm_joints)
    tcp = world.tcp_pose()
    q0 = world.data.qpos[world.arm_qpos].copy()
    rng = np.random.default_rng(3)
    for k in range(40):
        target = Pose(position_m=tuple(np.array(tcp.position_m) + rng.normal(size=3) * (0.003 if k % 2 else 0.1)),
                      quat_wxyz=tuple(np.array(tcp.quat_wxyz) + rng.normal(size=4) * 0.05))
        iters, tol = (20, 5e-4) if k % 2 else (150, 1e-3)
        res = ik.solve(target, q0, world.data.qpos, max_iters=iters, tol_pos_m=tol)
        q_ref, converged = _plain_dls(ik, target, q0, world.data.qpos, iters, tol)
        assert res.converged == converged
        assert np.array_equal(res.q_rad, q_ref)
