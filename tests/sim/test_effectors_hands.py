"""The two procedural hands: build, mount, stay stable, close towards the tcp and grasp."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from handoverkit.sim.effectors import dexterous, soft, soft19
from handoverkit.sim.effectors.base import EFFECTORS, EffectorKind, EffectorModel

pytestmark = pytest.mark.sim

HANDS = {"dexterous-hand": dexterous, "soft-hand": soft, "soft-hand-19": soft19}


def _mount(model: EffectorModel, gravity: bool = True, extra=None):
    world = mujoco.MjSpec()
    world.option.timestep = 0.002
    world.option.gravity = [0, 0, -9.81] if gravity else [0, 0, 0]
    site = world.worldbody.add_body(name="mount", pos=[0, 0, 0.5]).add_site(name="m")
    world.attach(model.build(), prefix="ee/", site=site)
    if extra is not None:
        extra(world)
    m = world.compile()
    return m, mujoco.MjData(m)


def _tcp_world(model: EffectorModel) -> np.ndarray:
    m, d = _mount(model)
    mujoco.mj_forward(m, d)
    return d.site("ee/tcp").xpos.copy()


def _run(m, d, ctrl, seconds: float) -> float:
    d.ctrl[:] = ctrl
    vmax = 0.0
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
        vmax = max(vmax, float(np.abs(d.qvel).max()))
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    return vmax


def _box_contacts(m, d, box_geom: int) -> set[str]:
    return {m.geom(c.geom1 if c.geom2 == box_geom else c.geom2).name.removeprefix("ee/")
            for c in d.contact[:d.ncon] if box_geom in (c.geom1, c.geom2)}


def _add_box(pos, half: float = 0.03, mass: float = 0.1):
    def extra(world: mujoco.MjSpec) -> None:
        body = world.worldbody.add_body(name="box", pos=list(pos))
        body.add_freejoint()
        body.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[half] * 3, mass=mass)
    return extra


@pytest.mark.parametrize("name", HANDS)
def test_registered_and_consistent(name):
    model = EFFECTORS.get(name)
    assert model.kind is (EffectorKind.DEXTEROUS if name == "dexterous-hand" else EffectorKind.SOFT)
    m = model.build().compile()
    assert len(model.ctrl_open) == len(model.ctrl_close) == m.nu
    for g in model.contact_geoms + HANDS[name].TIP_GEOMS:
        m.geom(g)  # raises KeyError if missing
    assert m.body("base").id == 1
    assert model.mass_kg == pytest.approx(m.body_subtreemass[m.body("base").id])
    # tcp z is the palm normal (base +x); the fingers run along base +z, i.e. tcp x.
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    R = d.site("tcp").xmat.reshape(3, 3)
    np.testing.assert_allclose(R[:, 2], [1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(R[:, 0], [0, 0, 1], atol=1e-9)
    # No part of the hand is a skin-coloured look-alike of the human giver's hand: grey/white only.
    rgb = m.geom_rgba[:, :3]
    assert np.all(rgb.max(axis=1) - rgb.min(axis=1) < 0.05)


@pytest.mark.parametrize("name", HANDS)
def test_open_then_close_is_stable_and_closes_towards_tcp(name):
    model = EFFECTORS.get(name)
    m, d = _mount(model)
    tips = [m.geom(f"ee/{g}").id for g in HANDS[name].TIP_GEOMS]
    tcp = m.site("ee/tcp").id
    v_open = _run(m, d, model.ctrl_open, 1.0)
    open_dist = np.linalg.norm(d.geom_xpos[tips] - d.site_xpos[tcp], axis=1)
    v_close = _run(m, d, model.ctrl_close, 1.0)
    closed_dist = np.linalg.norm(d.geom_xpos[tips] - d.site_xpos[tcp], axis=1)
    assert v_open < 1.0 and v_close < 50.0
    assert np.all(closed_dist < open_dist - 0.03), (open_dist, closed_dist)
    assert np.abs(d.qvel).max() < 0.5  # settled by the end of the second


def test_dexterous_has_20_actuated_hinges_in_documented_order():
    m = dexterous.build().compile()
    names = dexterous.joint_names()
    assert len(names) == len(set(names)) == m.nu == m.njnt == 20
    assert names[:4] == ("th_j0", "th_j1", "th_j2", "th_j3") and names[-1] == "lf_j3"
    for i, name in enumerate(names):
        assert m.actuator(i).name == name
        assert m.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
        j = m.actuator_trnid[i, 0]
        assert m.joint(j).name == name and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        assert m.jnt_limited[j] and m.actuator_forcelimited[i]
        lo, hi = m.jnt_range[j]
        assert -0.4 <= lo < hi <= 2.1  # radians, not degrees
    assert all(lo <= c <= hi for c, (lo, hi) in zip(dexterous.CTRL_CLOSE, m.actuator_ctrlrange))


def test_soft_hand_has_one_actuator_pulling_one_synergy_tendon():
    m = soft.build().compile()
    assert m.nu == 1 and m.ntendon == 1
    assert m.actuator_trntype[0] == mujoco.mjtTrn.mjTRN_TENDON
    adr, num = m.tendon_adr[0], m.tendon_num[0]
    wrapped = {m.joint(m.wrap_objid[adr + k]).name for k in range(num)}
    assert wrapped == set(soft.flexion_joint_names()) and len(wrapped) == m.njnt == 16
    assert np.all(m.jnt_stiffness > 0) and np.all(m.dof_damping > 0)
    assert m.actuator_ctrlrange[0, 1] == soft.SOFT_HAND.ctrl_close[0] > 0


# soft-hand-19's tool point is where its fingertips meet the thumb, for small objects: a 6 cm box
# there is not wrapped (docs/soft_handover.md).
@pytest.mark.parametrize("name", ["dexterous-hand", "soft-hand"])
def test_closing_on_a_free_6cm_box_grasps_it(name):
    model = EFFECTORS.get(name)
    tcp = _tcp_world(model)
    m, d = _mount(model, gravity=False, extra=_add_box(tcp))
    _run(m, d, model.ctrl_close, 1.5)
    touching = _box_contacts(m, d, m.geom("box").id)
    finger_geoms = {g for g in touching if g in model.contact_geoms and g != "palm"}
    assert len(finger_geoms) >= 3, touching
    assert len({g.split("_")[0] for g in finger_geoms}) >= 3, touching  # three different fingers
    assert np.linalg.norm(d.body("box").xpos - tcp) < 0.03


def test_soft_hand_adapts_when_one_finger_is_blocked():
    def obstacle(world: mujoco.MjSpec) -> None:
        # A fixed block just in front of the index finger's proximal phalanx (mount at z 0.5).
        pos = [soft.PALM_HALF[0] + 0.01, soft.FINGERS[0].y, 0.5 + soft.PALM_TOP_Z + 0.02]
        world.worldbody.add_geom(name="block", type=mujoco.mjtGeom.mjGEOM_BOX,
                                 size=[0.008, 0.008, 0.02], pos=pos)

    free_m, free_d = _mount(soft.SOFT_HAND)
    _run(free_m, free_d, soft.SOFT_HAND.ctrl_close, 1.0)
    m, d = _mount(soft.SOFT_HAND, extra=obstacle)
    _run(m, d, soft.SOFT_HAND.ctrl_close, 1.0)

    def q(model, data, joint):
        return data.qpos[model.joint(f"ee/{joint}").qposadr[0]]

    def flexion(model, data, prefix):
        return sum(q(model, data, f"{prefix}_j{k}") for k in (1, 2, 3))

    # The block stops the index at its root (its outer joints still curl round the block) ...
    assert q(m, d, "ff_j1") < 0.3 * q(free_m, free_d, "ff_j1")
    assert _box_contacts(m, d, m.geom("block").id) & {"ff_prox", "ff_mid", "ff_tip"}
    # ... and the others close as far as with nothing in the way.
    for prefix in ("mf", "rf", "lf", "th"):
        assert flexion(m, d, prefix) > 0.95 * flexion(free_m, free_d, prefix) > 1.0
