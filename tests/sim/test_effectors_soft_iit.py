"""soft-hand-iit, the Pisa/IIT SoftHand from its public description: its joints, size and mass, the
adaptive synergy (every finger closes; a stopped finger lets the others close) and the pinch."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from handoverkit.sim.effectors import EFFECTORS, soft_iit
from handoverkit.sim.effectors.soft import free_angles

pytestmark = pytest.mark.sim

FLEXIONS = ("j1", "j1m", "j2", "j2m", "j3", "j3m")


def _model(obstacle: bool = False) -> mujoco.MjModel:
    spec = soft_iit.build()
    spec.option.timestep = 0.002
    spec.option.gravity = [0, 0, 0]
    if obstacle:
        # a fixed block just in front of the middle finger's middle phalanx, nothing else in its way
        spec.worldbody.add_geom(name="block", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0.025, 0.007, 0.185],
                                size=[0.006, 0.006, 0.01], contype=1, conaffinity=2)
    return spec.compile()


def _close(m: mujoco.MjModel, ctrl, seconds: float = 1.2) -> mujoco.MjData:
    d = mujoco.MjData(m)
    d.ctrl[:] = ctrl
    for _ in range(int(seconds / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos))
    return d


def _q(m, d, name: str) -> float:
    return float(d.qpos[m.jnt_qposadr[m.joint(name).id]])


def _tip(m, d, name: str) -> np.ndarray:
    g = m.geom(name).id
    return d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1]


def test_nineteen_joints_fourteen_of_them_rolling_as_two_halves():
    m = _model()
    hinges = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    ties = [e for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT]
    assert (len(hinges), len(ties)) == (33, 14) and len(hinges) - len(ties) == 19
    assert [m.actuator(a).name for a in range(m.nu)] == ["synergy", "pinch"]
    assert EFFECTORS.get("soft-hand-iit").ctrl_close == (soft_iit.CLOSE_FORCE_N, 0.0)
    for p in ("ff", "mf", "rf", "lf"):
        for j in ("j1", "j2", "j3"):
            lo, hi = m.jnt_range[m.joint(f"{p}_{j}").id]
            assert (lo, hi) == (0.0, pytest.approx(np.pi / 4))  # 0-45 deg a half, 0-90 deg the joint


def test_size_and_mass_are_the_description_s():
    m = _model()
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    # link masses of soft_hand.inertia.xacro, in grams: 228 + 5 x 9 + 4 x (5 + 5 + 10) + 5 + 10
    hand = sum(m.body_mass[b] for b in range(m.nbody) if m.body(b).name not in ("world",)) - soft_iit.BASE_MASS
    assert hand == pytest.approx(0.368, abs=0.01)
    assert EFFECTORS.get("soft-hand-iit").mass_kg == pytest.approx(m.body_subtreemass[1])
    # knuckle to knuckle: middle 7 mm above index and ring, little 10 mm below them, 19.5 mm apart
    k = {p: d.xpos[m.body(f"{p}_knuckle").id] for p in ("ff", "mf", "rf", "lf")}
    assert k["mf"][2] - k["ff"][2] == pytest.approx(0.007, abs=1e-4)
    assert k["ff"][1] - k["mf"][1] == pytest.approx(0.0195, abs=1e-4)
    for p in ("ff", "mf", "rf", "lf"):  # first flexion joint to the tip pad's end: 5.7 cm of joints, the pad
        reach = np.linalg.norm(_tip(m, d, f"{p}_tip") - d.xanchor[m.joint(f"{p}_j1").id]) + soft_iit.RADIUS_M
        assert 0.085 < reach < 0.092, p


def test_the_synergy_closes_every_finger_and_the_thumb():
    m = _model()
    d = _close(m, [soft_iit.CLOSE_FORCE_N, 0.0])
    free = free_angles(m, "synergy", soft_iit.CLOSE_FORCE_N)
    for p in ("ff", "mf", "rf", "lf", "th"):
        names = [f"{p}_{j}" for j in FLEXIONS if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{p}_{j}") >= 0]
        for n in names:
            assert _q(m, d, n) > 0.9 * free[m.joint(n).id], n
    assert _q(m, d, "th_j0") > 1.2  # the thumb swings in front of the palm
    palm_x = d.geom_xpos[m.geom("palm").id][0]
    for p in ("ff", "mf", "rf", "lf"):
        assert _tip(m, d, f"{p}_tip")[0] - palm_x < 0.04  # curled back toward the palm


def test_a_stopped_finger_lets_the_others_close_and_its_halves_stay_together():
    free_m, blocked_m = _model(), _model(obstacle=True)
    ctrl = [soft_iit.CLOSE_FORCE_N, 0.0]
    free, blocked = _close(free_m, ctrl), _close(blocked_m, ctrl)
    stopped = sum(_q(blocked_m, blocked, f"mf_{j}") for j in FLEXIONS)
    assert stopped < 0.8 * sum(_q(free_m, free, f"mf_{j}") for j in FLEXIONS)  # the block holds it back
    for p in ("ff", "rf", "lf"):
        for j in FLEXIONS:
            assert _q(blocked_m, blocked, f"{p}_{j}") == pytest.approx(_q(free_m, free, f"{p}_{j}"), abs=0.03), (p, j)
    for j in ("j1", "j2", "j3"):  # a rolling joint: both halves equal, also where the block pushes
        assert _q(blocked_m, blocked, f"mf_{j}") == pytest.approx(_q(blocked_m, blocked, f"mf_{j}m"), abs=0.01)


def test_the_pinch_brings_thumb_and_index_tips_together_with_the_other_fingers_open():
    m = _model()
    d = _close(m, [0.0, soft_iit.PINCH_MEET_N], seconds=1.5)
    gap = np.linalg.norm(_tip(m, d, "th_tip") - _tip(m, d, "ff_tip")) - 2 * soft_iit.RADIUS_M
    assert gap < 0.006, gap
    for p in ("mf", "rf", "lf"):
        assert all(abs(_q(m, d, f"{p}_{j}")) < 0.02 for j in FLEXIONS)
