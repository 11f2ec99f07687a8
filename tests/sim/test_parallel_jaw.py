"""The parallel jaw as the Franka Hand: its fingers close at the hand's speed, and the squeeze on
whatever is between the pads stays within its rated force."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from handoverkit.sim.effectors.base import EFFECTORS
from handoverkit.sim.effectors.parallel_jaw import FINGER_SPEED_MPS, GRIP_FORCE_N, STROKE_M

pytestmark = pytest.mark.sim


def _mounted(extra=None):
    world = mujoco.MjSpec()
    world.option.timestep = 0.002
    world.option.gravity = [0, 0, 0]
    site = world.worldbody.add_body(name="mount", pos=[0, 0, 0.5]).add_site(name="m")
    world.attach(EFFECTORS.get("parallel-jaw").build(), prefix="ee/", site=site)
    if extra is not None:
        extra(world)
    m = world.compile()
    return m, mujoco.MjData(m)


def test_the_fingers_close_at_the_franka_hands_speed():
    m, d = _mounted()
    left = m.joint("ee/left_slide")
    d.ctrl[0] = STROKE_M
    speeds = []
    for _ in range(300):  # 0.6 s: most of the stroke
        mujoco.mj_step(m, d)
        speeds.append(abs(float(d.qvel[left.dofadr[0]])))
    assert max(speeds) < 1.3 * FINGER_SPEED_MPS, f"a finger closed at {max(speeds):.3f} m/s"
    assert max(speeds) > 0.8 * FINGER_SPEED_MPS, "the fingers barely moved"


def test_the_squeeze_on_a_fixed_finger_between_the_pads_stays_within_the_rating():
    """A 2 cm rod (a finger) fixed between the pads: the pads press on it with at most the
    Franka Hand's continuous 70 N, also while they meet it."""

    def rod(world):
        tcp_z = 0.5 + 0.06 + 2 * 0.027 - 0.01
        body = world.worldbody.add_body(name="rod", pos=[0, 0, tcp_z])
        body.add_geom(name="rod", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.01, 0.03], quat=[0.7071, 0.7071, 0, 0])

    m, d = _mounted(rod)
    g = m.geom("rod").id
    d.ctrl[0] = STROKE_M
    peak = 0.0
    f6 = np.zeros(6)
    for _ in range(1000):
        mujoco.mj_step(m, d)
        total = 0.0
        for i in range(d.ncon):
            if g in (d.contact[i].geom1, d.contact[i].geom2):
                mujoco.mj_contactForce(m, d, i, f6)
                total += abs(f6[0])
        peak = max(peak, total)
    assert peak > 5.0, "the pads never reached the rod"
    assert peak <= GRIP_FORCE_N, f"{peak:.0f} N on the rod"
