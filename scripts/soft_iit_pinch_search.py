"""Search soft-hand-iit's pinch posture (`soft_iit.PINCH`) from its kinematics alone.

    .venv/bin/python scripts/soft_iit_pinch_search.py     # about a minute on 2 cores

The pinch synergy moves thumb abduction, the thumb's two rolling joints and the index's three on a
straight line in joint space (each half at the same angle) from open to PINCH. Wanted: the tip
pads touching at PINCH (gap 0) and, first, the pinch point as low as possible, that is the least
depth that any thumb or index link sweeps past where the tips meet on the way (the baseline keeps
that depth plus a margin above the giver's palm, so it decides how low on an object the pinch
can close); then as head-on as possible. The cost weighs the three; differential evolution with a
fixed seed minimises it. (Weighing head-on first, 133 deg at 1.6 cm of depth, took 1 of 12
baseline episodes on six small objects; this weighting, 89 deg at 0.9 cm, took 3 of 12.)
"""
from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import differential_evolution

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.sim.effectors import soft_iit

JOINTS = ("th_j0", "th_j1", "th_j2", "ff_j1", "ff_j2", "ff_j3")  # th_j2 searched too (it came out 0)
BOUNDS = [(0.0, np.pi / 2)] + [(0.0, soft_iit.HALF_MAX)] * 5
DEPTH_WEIGHT, ANGLE_WEIGHT = 1000.0, 0.1

model = soft_iit.build().compile()
data = mujoco.MjData(model)
tcp = model.site("tcp").id
links = [model.geom(n).id for n in soft_iit.CONTACT_GEOMS if n.startswith(("th_", "ff_"))]


def _pose(x, scale: float = 1.0) -> None:
    data.qpos[:] = 0.0
    for name, angle in zip(JOINTS, x):
        for half in (name, name + "m"):
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, half) >= 0:
                data.qpos[model.jnt_qposadr[model.joint(half).id]] = angle * scale
    mujoco.mj_kinematics(model, data)


def _tool_z(point) -> float:
    return float((point - data.site_xpos[tcp]) @ data.site_xmat[tcp].reshape(3, 3)[:, 2])


def _lowest() -> float:
    out = -np.inf
    for g in links:
        axis = data.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g, 1]
        out = max(out, *(_tool_z(data.geom_xpos[g] + s * axis) + model.geom_size[g, 0] for s in (1, -1)))
    return out


def figures(x) -> tuple[float, float, float]:
    """(tip gap (m), angle between the tip pads (deg), depth swept past the meeting point (m))."""
    reach = max(_pose(x, s) or _lowest() for s in np.linspace(0.0, 1.0, 21))
    _pose(x)
    ends, axes = [], []
    for name in ("th_tip", "ff_tip"):
        g = model.geom(name).id
        axes.append(data.geom_xmat[g].reshape(3, 3)[:, 2])
        ends.append(data.geom_xpos[g] + axes[-1] * model.geom_size[g, 1])
    gap = float(np.linalg.norm(ends[0] - ends[1])) - 2 * soft_iit.RADIUS_M
    angle = float(np.degrees(np.arccos(np.clip(axes[0] @ axes[1], -1.0, 1.0))))
    return gap, angle, reach - _tool_z((ends[0] + ends[1]) / 2)


def cost(x) -> float:
    gap, angle, depth = figures(x)
    return 1e5 * gap ** 2 + ANGLE_WEIGHT * ((180.0 - angle) / 180.0) ** 2 + DEPTH_WEIGHT * depth ** 2


def main() -> int:
    now = figures([soft_iit.PINCH.get(j, 0.0) for j in JOINTS])
    print(f"PINCH now: gap {100 * now[0]:.2f} cm, {now[1]:.0f} deg, depth {100 * now[2]:.2f} cm")
    best = differential_evolution(cost, BOUNDS, seed=0, maxiter=150, tol=1e-8)
    gap, angle, depth = figures(best.x)
    print("searched:", {j: round(float(v), 2) for j, v in zip(JOINTS, best.x)})
    print(f"gap {100 * gap:.2f} cm, {angle:.0f} deg, depth {100 * depth:.2f} cm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
