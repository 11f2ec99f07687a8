"""The soft hand with the SoftHand's layout: 19 joints, a thumb that opposes late, a pinch synergy."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from handoverkit.sim.effectors import soft19
from handoverkit.sim.effectors.soft import free_angles

pytestmark = pytest.mark.sim


def _model() -> mujoco.MjModel:
    return soft19.build().compile()


def _pose(m: mujoco.MjModel, tendon: str, force_n: float) -> mujoco.MjData:
    d = mujoco.MjData(m)
    for j, angle in free_angles(m, tendon, force_n).items():
        d.qpos[m.jnt_qposadr[j]] = angle
    mujoco.mj_kinematics(m, d)
    return d


def _tip(m, d, name: str) -> np.ndarray:
    g = m.geom(name).id
    return d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1]


def test_nineteen_hinges_two_tendons_two_motors():
    m = _model()
    assert m.njnt == 19 and all(m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in range(m.njnt))
    assert m.ntendon == 2 and m.nu == 2
    assert [m.actuator(a).name for a in range(m.nu)] == ["synergy", "pinch"]
    synergy = {int(m.wrap_objid[m.tendon_adr[0] + k]) for k in range(m.tendon_num[0])}
    assert {m.joint(j).name for j in synergy} == set(soft19.flexion_joint_names())
    # the abduction joints are springs only
    assert all(m.joint(f"{f.prefix}_j0").id not in synergy for f in soft19.FINGERS)


def test_in_the_preshape_thumb_and_fingertips_reach_about_equally_far():
    m = _model()
    tcp = m.site("tcp").id
    d = _pose(m, "synergy", 0.5 * soft19.CLOSE_FORCE_N)
    R, p = d.site_xmat[tcp].reshape(3, 3), d.site_xpos[tcp]
    along = {name: float((_tip(m, d, name) - p) @ R[:, 2]) for name in ("th_tip", "mf_tip", "ff_tip")}
    # the one-synergy hand's pre-opposed thumb leads its fingertips by about 6 cm
    assert abs(along["th_tip"] - along["mf_tip"]) < 0.02, along
    open_d = _pose(m, "synergy", 0.0)
    assert float((_tip(m, open_d, "th_tip") - open_d.site_xpos[tcp]) @ R[:, 2]) < 0.0  # open: beside the palm


def test_full_pinch_pull_brings_thumb_and_index_tips_together_with_the_other_fingers_open():
    m = _model()
    d = _pose(m, "pinch", soft19.PINCH_MEET_N)
    gap = np.linalg.norm(_tip(m, d, "th_tip") - _tip(m, d, "ff_tip")) - soft19.THUMB_RADIUS - soft19.FINGERS[0].radius
    assert abs(gap) < 0.005, gap  # the rest of the pull squeezes
    for f in soft19.FINGERS[1:]:
        assert d.qpos[m.jnt_qposadr[m.joint(f"{f.prefix}_j1").id]] == 0.0


def test_the_pinch_closes_in_physics_too():
    m = _model()
    m.opt.gravity[:] = 0
    d = mujoco.MjData(m)
    d.ctrl[:] = [0.0, soft19.PINCH_MEET_N]
    for _ in range(1500):
        mujoco.mj_step(m, d)
    target = _pose(m, "pinch", soft19.PINCH_MEET_N)
    for name in soft19.PINCH:
        q = m.jnt_qposadr[m.joint(name).id]
        assert abs(d.qpos[q] - target.qpos[q]) < 0.05, name
