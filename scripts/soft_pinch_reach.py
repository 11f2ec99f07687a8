"""How high above the giver's palm a palm-avoiding thumb-index pinch of the simulated soft hand can
close: the measurement behind the baseline's grasp failures in docs/soft_handover.md.

The soft seed's baseline closes thumb and index only, the hand held clear of the palm. Whatever
second synergy drives that pinch, the thumb and index tips must meet (the pinch point) while no
part of the hand, over the closing motion, comes nearer to the palm than the clearance. This
script searches, over every thumb and index posture the joints allow, for pinch postures (tips
touching) that keep the pinch point as near as possible to the lowest point the hand sweeps
while closing from half-way (the pre-shape) to the pinch, for approach directions tilted about
the tool's thumb-side axis; it prints the best margin found. The pinch point then lies at least
that margin plus the clearance above the palm: objects lower than that are pinched above.

    .venv/bin/python scripts/soft_pinch_reach.py [--starts 12]
"""
from __future__ import annotations

import argparse

import mujoco
import numpy as np
from scipy.optimize import minimize

from handoverkit.sim.effectors import soft

JOINTS = ("th_j0", "th_j1", "th_j2", "th_j3", "ff_j1", "ff_j2", "ff_j3")


class Hand:
    def __init__(self) -> None:
        self.m = soft.build().compile()
        self.d = mujoco.MjData(self.m)
        self.jid = [self.m.joint(n).id for n in JOINTS]
        self.tcp = self.m.site("tcp").id
        self.caps = [g for g in range(self.m.ngeom) if self.m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
        self.lo = np.array([self.m.jnt_range[j][0] for j in self.jid])
        self.hi = np.array([self.m.jnt_range[j][1] for j in self.jid])
        self.radii = soft.THUMB_RADIUS + soft.FINGERS[0].radius

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, d = self.m, self.d
        d.qpos[:] = 0
        for j, v in zip(self.jid, q):
            d.qpos[m.jnt_qposadr[j]] = v
        mujoco.mj_kinematics(m, d)
        return d.site_xmat[self.tcp].reshape(3, 3).copy(), d.site_xpos[self.tcp].copy()

    def tip(self, name: str) -> np.ndarray:
        g = self.m.geom(name).id
        return self.d.geom_xpos[g] + self.d.geom_xmat[g].reshape(3, 3)[:, 2] * self.m.geom_size[g, 1]

    def pinch(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """(gap between the tip pads in m, the pinch point in the tool frame)."""
        R, p = self.pose(q)
        a, b = self.tip("th_tip"), self.tip("ff_tip")
        return float(np.linalg.norm(a - b) - self.radii), R.T @ ((a + b) / 2 - p)

    def lowest(self, q: np.ndarray, u: np.ndarray, s0: float = 0.5) -> float:
        """The farthest any capsule surface reaches along tool-frame direction `u` while the
        posture goes from s0 * q to q (the synergy is linear in the tendon force)."""
        m, d, best = self.m, self.d, -np.inf
        for s in np.linspace(s0, 1.0, 11):
            R, p = self.pose(s * q)
            for g in self.caps:
                ax = d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1]
                for e in (d.geom_xpos[g] + ax, d.geom_xpos[g] - ax):
                    best = max(best, float((R.T @ (e - p)) @ u) + float(m.geom_size[g, 0]))
        return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=12, help="random starts of the posture search per tilt")
    args = ap.parse_args()
    hand = Hand()
    rng = np.random.default_rng(0)
    print("tilt (deg)  margin (cm)  pinch posture (rad: th_j0..3, ff_j1..3)")
    best_all = np.inf
    for tilt in (-45, -30, -15, 0, 15, 30):
        u = np.array([np.sin(np.radians(tilt)), 0.0, np.cos(np.radians(tilt))])

        def cost(q: np.ndarray, u: np.ndarray = u) -> float:
            gap, pt = hand.pinch(q)
            return 1e4 * gap ** 2 + hand.lowest(q, u) - float(pt @ u)

        runs = [minimize(cost, x0, bounds=list(zip(hand.lo, hand.hi)), method="Powell",
                         options={"maxiter": 3000, "xtol": 1e-4})
                for x0 in rng.uniform(hand.lo, hand.hi, (args.starts, len(JOINTS)))]
        ok = [r for r in runs if hand.pinch(r.x)[0] < 0.002]  # tips within 2 mm: a pinch
        if not ok:
            print(f"{tilt:10d}  no pinch posture found")
            continue
        r = min(ok, key=lambda r: hand.lowest(r.x, u) - float(hand.pinch(r.x)[1] @ u))
        margin = hand.lowest(r.x, u) - float(hand.pinch(r.x)[1] @ u)
        best_all = min(best_all, margin)
        print(f"{tilt:10d}  {100 * margin:11.1f}  {np.round(r.x, 2).tolist()}")
    print(f"best margin: {100 * best_all:.1f} cm; with the baseline's 1 cm clearance the pinch closes at least "
          f"{100 * best_all + 1:.1f} cm above the palm")


if __name__ == "__main__":
    main()
