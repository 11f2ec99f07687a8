"""Measure the stiffness an impedance-controlled arm shows along each tool axis.

Hold the tool pose, push the tool point with a constant force along each tool axis in turn, wait
for the arm to settle, and divide the force by the displacement."""
from __future__ import annotations

import mujoco
import numpy as np

from handoverkit.control.impedance import CartesianImpedance
from handoverkit.control.robots.base import ImpedanceGains
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld


def _settle(world: SimWorld, ctl: CartesianImpedance, target, force_world, seconds: float = 1.5):
    m, d = world.model, world.data
    body = m.site_bodyid[world.tcp_site]
    for _ in range(int(seconds / world.dt)):
        r = d.site_xpos[world.tcp_site] - d.xipos[body]  # the force acts at the tool frame's origin
        d.xfrc_applied[body, :3], d.xfrc_applied[body, 3:] = force_world, np.cross(r, force_world)
        ctl.apply(d, target)
        mujoco.mj_step(m, d)
    d.xfrc_applied[body] = 0
    return d.site_xpos[world.tcp_site].copy()


def measure_tool_stiffness(arm: str, stiffness: tuple[float, float, float, float, float, float], force_n: float = 10.0) -> list[float]:
    """Measured translational stiffness (N/m) along tool x, y, z of `arm` under `stiffness`."""
    world = SimWorld(build_scene(SceneConfig(arm=arm, object="golf-ball", cameras=())), seed=0)
    ctl = CartesianImpedance(world.model, world.tcp_site, world.arm_dofs, world.arm_actuators,
                             ImpedanceGains(stiffness=stiffness, max_force_n=200.0))
    ctl.posture_rad = world.data.qpos[world.arm_qpos].copy()
    target = world.tcp_pose()
    R = world.data.site_xmat[world.tcp_site].reshape(3, 3).copy()
    p0 = _settle(world, ctl, target, np.zeros(3))
    measured = []
    for axis in range(3):
        p1 = _settle(world, ctl, target, force_n * R[:, axis])
        measured.append(float(force_n / ((p1 - p0) @ R[:, axis])))
        _settle(world, ctl, target, np.zeros(3))
    world.close()
    return measured
