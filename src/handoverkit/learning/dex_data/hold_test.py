"""One object and the free-floating dexterous hand in a MuJoCo world without gravity: place the hand,
measure its initial penetration, close it from a taxonomy's initial to its final joints (fingers stop
at contact and squeeze, `ClosingMotion`), and run the hold test.

Hold test (DexGraspBench's force-closure protocol, stricter than the seed's "slight shake"): after
closing and squeezing, an external force of 10 x the object's mass (newtons: 10 * m, as DexGraspBench's
`xfrc_applied = 10 * direction * obj_mass`, i.e. about one g of acceleration) pushes the object's
centre of mass along each of +x, -x, +y, -y, +z, -z (object frame) for `hold_s` (2 s) each, from the
same squeezed state; the grasp holds if in every one the object moves < 5 cm and turns < 15 deg.

The hand's base is a mocap body (kinematically fixed where it is put, as a hand on a stiff arm);
the object is the only free body, built at the world origin, so world frame = initial object frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.sim_effectors import ClosingMotion
from handoverkit.core.geometry import matrix_to_quat, quat_to_matrix, rotation_angle_rad
from handoverkit.sim.effectors.dexterous import DEXTEROUS_HAND, TCP_POS, TCP_QUAT
from handoverkit.sim.objects import ObjectModel, add_object_body

FORCE_PER_KG = 10.0  # N per kg of object (DexGraspBench)
MAX_SHIFT_M, MAX_TURN_DEG = 0.05, 15.0
MAX_PENETRATION_M = 0.01
DIRECTIONS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
CHECK_EVERY_S = 0.1  # how often the object's drift is checked during a push (a failure ends the test)
CLOSE_S, SQUEEZE_S = 0.5, 0.3  # the closing motion's duration, then time for the squeeze to build up


@dataclass(frozen=True, kw_only=True)
class HoldResult:
    success: bool
    penetration_m: float  # deepest hand-object overlap at the initial joints, before closing
    q_final_rad: NDArray[np.float64]  # the 20 joints where the fingers stopped (NaN if never closed)
    fingers_in_contact: int  # after closing and squeezing
    reason: str  # "held" | "penetration" | "no-contact" | "slipped +x" ...


def tcp_to_base(p_tcp: NDArray[np.float64], R_tcp: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The hand base's pose (position, rotation) that puts the tcp at (p_tcp, R_tcp)."""
    R_base_tcp = quat_to_matrix(np.array(TCP_QUAT))
    R_base = R_tcp @ R_base_tcp.T
    return p_tcp - R_base @ np.array(TCP_POS), R_base


class GraspWorld:
    """A compiled hand + object model, reused for every grasp on that object (compiling costs ~50 ms)."""

    def __init__(self, obj: ObjectModel, *, timestep_s: float = 0.002, noslip: int = 3) -> None:
        spec = mujoco.MjSpec()
        spec.option.timestep = timestep_s
        spec.option.gravity = [0.0, 0.0, 0.0]
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.noslip_iterations = noslip
        mount = spec.worldbody.add_body(name="hand_mount", mocap=True)
        spec.attach(DEXTEROUS_HAND.build(), prefix="ee/", frame=mount.add_frame())
        add_object_body(spec.worldbody, obj, name="object")
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.mass_kg = obj.mass_kg
        m = self.model
        self.object_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        self.object_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == self.object_body}
        self.ee_actuators = np.arange(m.nu)
        self._hand_qadr = np.array([m.jnt_qposadr[m.actuator_trnid[a, 0]] for a in range(m.nu)])
        self._hand_dadr = np.array([m.jnt_dofadr[m.actuator_trnid[a, 0]] for a in range(m.nu)])
        self._obj_qadr = m.jnt_qposadr[m.body_jntadr[self.object_body]]
        # ClosingMotion drives a SimWorld; this stand-in has the few attributes it reads.
        self._world = SimpleNamespace(scene=SimpleNamespace(effector=DEXTEROUS_HAND), model=m, data=self.data,
                                      object_geoms=self.object_geoms, ee_actuators=self.ee_actuators, time_s=0.0)

    # ---- placing ------------------------------------------------------------------------------
    def place(self, p_base: NDArray[np.float64], R_base: NDArray[np.float64], q_rad: NDArray[np.float64]) -> None:
        """Object back at the origin at rest, hand base at (p_base, R_base) with joints q_rad."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.mocap_pos[0], d.mocap_quat[0] = p_base, matrix_to_quat(R_base)
        d.qpos[self._hand_qadr] = q_rad
        d.ctrl[:] = q_rad
        mujoco.mj_forward(m, d)

    def penetration_m(self) -> float:
        """Deepest overlap between hand and object geoms in the current state (0 if apart)."""
        d = self.data
        deepest = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if (c.geom1 in self.object_geoms) != (c.geom2 in self.object_geoms):
                deepest = max(deepest, -float(c.dist))
        return deepest

    def _fingers_touching(self) -> int:
        m, d = self.model, self.data
        bodies = set()
        for i in range(d.ncon):
            c = d.contact[i]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if b in self.object_geoms and a not in self.object_geoms:
                    bodies.add(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, a)[3:5])
        return len(bodies - {"pa", "fl"})  # palm and flange are no finger

    def _object_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        q = self.data.qpos[self._obj_qadr:self._obj_qadr + 7]
        return q[:3].copy(), quat_to_matrix(q[3:7])

    # ---- closing and holding ----------------------------------------------------------------
    def close(self, q_initial: NDArray[np.float64], q_final: NDArray[np.float64]) -> None:
        """Run the closing motion until every finger stopped or the motion ended, then squeeze."""
        m, d = self.model, self.data
        motion = ClosingMotion(q_initial=q_initial, q_final=q_final, duration_s=CLOSE_S, t0_s=0.0)
        world = cast("object", self._world)
        while True:
            self._world.time_s = d.time
            done = motion.step(world)  # type: ignore[arg-type]
            mujoco.mj_step(m, d)
            if done:
                break
        for _ in range(int(round(SQUEEZE_S / m.opt.timestep))):
            mujoco.mj_step(m, d)

    def hold(self, hold_s: float = 2.0) -> str:
        """Push the squeezed grasp along the six directions; "held" or the first direction that failed."""
        m, d = self.model, self.data
        p0, R0 = self._object_pose()
        state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        chunk = max(1, int(round(CHECK_EVERY_S / m.opt.timestep)))
        checks = max(1, int(round(hold_s / CHECK_EVERY_S)))
        for k, direction in enumerate(DIRECTIONS):
            mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            d.xfrc_applied[:] = 0.0
            d.xfrc_applied[self.object_body, :3] = FORCE_PER_KG * self.mass_kg * direction
            for _ in range(checks):
                mujoco.mj_step(m, d, chunk)
                p, R = self._object_pose()
                if (np.linalg.norm(p - p0) >= MAX_SHIFT_M
                        or np.degrees(rotation_angle_rad(R, R0)) >= MAX_TURN_DEG):
                    d.xfrc_applied[:] = 0.0
                    return f"slipped {'+-'[k % 2]}{'xyz'[k // 2]}"
        d.xfrc_applied[:] = 0.0
        return "held"

    def try_grasp(self, p_base: NDArray[np.float64], R_base: NDArray[np.float64], q_initial: NDArray[np.float64],
                  q_final: NDArray[np.float64], *, hold_s: float = 2.0) -> HoldResult:
        """Place, check penetration, close, squeeze, hold-test."""
        self.place(p_base, R_base, q_initial)
        pen = self.penetration_m()
        nan = np.full(20, np.nan)
        if pen > MAX_PENETRATION_M:
            return HoldResult(success=False, penetration_m=pen, q_final_rad=nan, fingers_in_contact=0,
                              reason="penetration")
        self.close(q_initial, q_final)
        q = self.data.qpos[self._hand_qadr].copy()
        fingers = self._fingers_touching()
        if fingers < 2:  # one finger (or the palm alone) cannot hold against six pushes
            return HoldResult(success=False, penetration_m=pen, q_final_rad=q, fingers_in_contact=fingers,
                              reason="no-contact")
        reason = self.hold(hold_s)
        return HoldResult(success=reason == "held", penetration_m=pen, q_final_rad=q, fingers_in_contact=fingers,
                          reason=reason)


__all__ = ["DIRECTIONS", "FORCE_PER_KG", "MAX_PENETRATION_M", "MAX_SHIFT_M", "MAX_TURN_DEG", "GraspWorld",
           "HoldResult", "tcp_to_base"]
