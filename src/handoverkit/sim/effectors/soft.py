"""A procedural underactuated soft hand in the spirit of the Pisa/IIT SoftHand.

Five fingers of compliant hinges are closed by ONE actuator through a single synergy: a fixed
tendon that couples every flexion joint (and the thumb's opposition) with its own pulley radius.
The actuator pulls the tendon with a force, so every coupled joint gets radius x force of torque
whatever the others do; a finger stopped by contact simply stops while the rest keep closing, and
the hand wraps around objects it was never told the shape of. Springs in every joint open it
again when the force is released.

Frame: body "base" sits on the flange; the palm extends along base +z and faces base +x, thumb on
the +y side. Site "tcp" is in front of the palm's upper half, where a wrapped object's centre
sits; its z axis is the palm normal (the approach direction) and its x axis points along the
fingers. The one actuator, "synergy", takes the tendon force in newtons: 0 (open) to
CLOSE_FORCE_N (closed).

Joints, all hinges in the tendon: th_j0 (thumb opposition; the thumb rests already half
opposed), th_j1..th_j3 (thumb flexions), then ff/mf/rf/lf_j1..j3 (MCP, PIP, DIP flexion of
index, middle, ring, little; the fingers have no abduction joint). Positive angles close.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import SceneError
from handoverkit.core.geometry import matrix_to_quat
from handoverkit.sim.effectors.base import EFFECTORS, EffectorKind, EffectorModel

PALM_HALF = (0.014, 0.045, 0.045)  # thickness (x), width (y), length (z)
WRIST_H = 0.02
PALM_TOP_Z = WRIST_H + 2 * PALM_HALF[2]
# Where a 5-7 cm object sits when wrapped: against the palm, just under the finger roots.
TCP_POS = (PALM_HALF[0] + 0.03, 0.0, 0.078)
TCP_QUAT = tuple(matrix_to_quat(np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])))

DARK, LIGHT = (0.22, 0.23, 0.25, 1.0), (0.80, 0.81, 0.83, 1.0)
# Collide with the world but not with the hand's own parts (see dexterous.py for the bit logic).
HAND_CONTYPE, HAND_CONAFFINITY = 2, 1
# The silicone-covered pads: a slower contact time constant than MuJoCo's default 0.02 s lets
# objects sink in a little, and priority makes these parameters win over the other geom's.
PAD_SOLREF, PAD_SOLIMP = (0.035, 1.0), (0.8, 0.95, 0.004, 0.5, 2.0)
PAD_FRICTION = (1.0, 0.01, 0.0001)

CLOSE_FORCE_N = 60.0  # full tendon pull: holds 0.5 kg wrapped against the palm
# The grasp pre-shape's closure (the soft pipelines' `preshape` default for this hand): each joint
# at 35 % of its closed angle, the fingertips the lowest part of the hand.
PRESHAPE = 0.35


@dataclass(frozen=True)
class SynergyJoint:
    range: tuple[float, float]
    pulley_m: float  # moment arm of the synergy tendon: torque = pulley_m * tendon force
    closed: float  # where the spring balances the full closing force with nothing in the way

    @property
    def stiffness(self) -> float:
        return self.pulley_m * CLOSE_FORCE_N / self.closed


# The pulleys split the one tendon force into joint torques and the springs say how far each
# joint goes for it: together they are the synergy, the shape the hand closes to when nothing is
# in the way. The thumb's base flexion has the largest pulley and a stiff spring: it must push
# back against all four fingers, from under the object, without folding away.
FLEX = (SynergyJoint((0.0, 1.6), 0.010, 1.1), SynergyJoint((0.0, 1.7), 0.007, 1.25),
        SynergyJoint((0.0, 1.4), 0.005, 0.85))
THUMB = (SynergyJoint((0.0, 0.8), 0.009, 0.35), SynergyJoint((0.0, 1.2), 0.018, 0.35),
         SynergyJoint((0.0, 1.2), 0.012, 0.4), SynergyJoint((0.0, 1.3), 0.007, 0.55))
# Without it the springs (0.3-3 Nm/rad on ~1e-5 kg m^2 links) ring too fast for a 2 ms step.
ARMATURE = 5e-4
DAMPING_RATIO = 0.9


@dataclass(frozen=True)
class _Finger:
    prefix: str
    y: float
    z_drop: float
    lengths: tuple[float, float, float]
    radius: float


FINGERS = (
    _Finger("ff", 0.0285, 0.000, (0.045, 0.026, 0.022), 0.009),
    _Finger("mf", 0.0095, -0.002, (0.048, 0.028, 0.023), 0.009),
    _Finger("rf", -0.0095, 0.000, (0.045, 0.026, 0.022), 0.0088),
    _Finger("lf", -0.0285, 0.006, (0.040, 0.023, 0.020), 0.0082),
)
THUMB_LENGTHS, THUMB_RADIUS = (0.045, 0.035, 0.03), 0.0098
THUMB_POS = (0.003, 0.017, 0.015)
THUMB_SPLAY = 1.48  # rad between thumb and fingers, measured in the palm plane
THUMB_PREOPPOSED = 1.3  # rad about the palm's long axis: at rest the thumb already points forward
FINGER_LINKS, THUMB_LINKS = ("prox", "mid", "tip"), ("meta", "prox", "tip")
LINK_MASS = (0.02, 0.012, 0.008)
PALM_MASS, WRIST_MASS = 0.3, 0.06


def flexion_joint_names() -> tuple[str, ...]:
    """The joints the synergy tendon wraps, thumb opposition first."""
    return ("th_j0",) + tuple(f"{p}_j{k}" for p in ("th",) + tuple(f.prefix for f in FINGERS)
                              for k in (1, 2, 3))


def hinge(body: mujoco.MjsBody, name: str, axis, joint_range: tuple[float, float], stiffness: float) -> None:
    """A sprung hinge of a soft hand, damped near critically on the shared armature."""
    body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis),
                   range=list(joint_range), limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                   stiffness=[stiffness, 0, 0], springref=0.0, armature=ARMATURE,
                   damping=[2 * DAMPING_RATIO * np.sqrt(stiffness * ARMATURE), 0, 0])


def synergy_hinge(body: mujoco.MjsBody, tendon: mujoco.MjsTendon, name: str, axis, j: SynergyJoint) -> None:
    """A hinge the synergy tendon wraps with the joint's pulley."""
    hinge(body, name, axis, j.range, j.stiffness)
    tendon.wrap_joint(name, j.pulley_m)


def capsule_link(body: mujoco.MjsBody, name: str, length_m: float, radius_m: float, mass_kg: float) -> None:
    """A phalanx along the body's z axis, with the silicone pads' contact parameters."""
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, length_m],
                  size=[radius_m, 0, 0], mass=mass_kg, rgba=list(LIGHT), contype=HAND_CONTYPE,
                  conaffinity=HAND_CONAFFINITY, condim=4, priority=1, friction=list(PAD_FRICTION),
                  solref=list(PAD_SOLREF), solimp=list(PAD_SOLIMP))


def _add_chain(parent: mujoco.MjsBody, tendon: mujoco.MjsTendon, prefix: str, links, pos, quat,
               joints, lengths, radius: float, first_axis=None) -> None:
    body = parent.add_body(name=f"{prefix}_{links[0]}", pos=list(pos), quat=list(quat))
    if first_axis is not None:
        synergy_hinge(body, tendon, f"{prefix}_j0", first_axis, joints[0])
        joints = joints[1:]
    for k in range(3):
        if k > 0:
            body = body.add_body(name=f"{prefix}_{links[k]}", pos=[0, 0, lengths[k - 1]])
        synergy_hinge(body, tendon, f"{prefix}_j{k + 1}", (0, 1, 0), joints[k])
        capsule_link(body, f"{prefix}_{links[k]}", lengths[k] - radius if k == 2 else lengths[k], radius, LINK_MASS[k])


def _thumb_rest_frame() -> np.ndarray:
    """Columns x, y, z of the resting thumb in base: z along it, y its flexion axis.

    Flat, the thumb would lie in the palm plane with its flexion axis on the palm normal; the
    soft hand's rest pose turns it THUMB_PREOPPOSED about the palm's long axis already.
    """
    s, c = np.sin(THUMB_SPLAY), np.cos(THUMB_SPLAY)
    flat = np.stack([[0.0, -c, s], [1.0, 0.0, 0.0], [0.0, s, c]], axis=1)
    a = -THUMB_PREOPPOSED
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return Rz @ flat


def palm_spec(tcp_pos_m: tuple[float, float, float]) -> tuple[mujoco.MjSpec, mujoco.MjsBody]:
    """A soft hand's spec with its body "base": wrist, palm and the tool point at `tcp_pos_m`."""
    spec = mujoco.MjSpec()
    spec.modelname = "soft_hand"
    spec.compiler.degree = False
    base = spec.worldbody.add_body(name="base")
    base.add_geom(name="wrist", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=[0, 0, WRIST_H / 2],
                  size=[0.032, WRIST_H / 2, 0], mass=WRIST_MASS, rgba=list(DARK),
                  contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY)
    base.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0, 0, WRIST_H + PALM_HALF[2]],
                  size=list(PALM_HALF), mass=PALM_MASS, rgba=list(DARK), condim=4, priority=1,
                  friction=list(PAD_FRICTION), solref=list(PAD_SOLREF), solimp=list(PAD_SOLIMP),
                  contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY)
    base.add_site(name="tcp", pos=list(tcp_pos_m), quat=list(TCP_QUAT), size=[0.005, 0, 0],
                  rgba=[1, 0.2, 0.2, 0.5])
    return spec, base


def build() -> mujoco.MjSpec:
    spec, base = palm_spec(TCP_POS)

    tendon = spec.add_tendon(name="synergy")
    rest = _thumb_rest_frame()
    # Opposition turns about the palm's long axis (-z in base), like the dexterous hand's thumb.
    _add_chain(base, tendon, "th", THUMB_LINKS, THUMB_POS, matrix_to_quat(rest), THUMB,
               THUMB_LENGTHS, THUMB_RADIUS, first_axis=rest.T @ [0.0, 0.0, -1.0])
    for f in FINGERS:
        _add_chain(base, tendon, f.prefix, FINGER_LINKS, (0, f.y, PALM_TOP_Z - f.z_drop),
                   (1, 0, 0, 0), FLEX, f.lengths, f.radius)

    add_tendon_motors(spec, {"synergy": CLOSE_FORCE_N})
    return spec


def add_tendon_motors(spec: mujoco.MjSpec, max_force_n: dict[str, float]) -> None:
    """One motor per named tendon, its control the pull in newtons from 0 (open) to the maximum."""
    for name, f_max in max_force_n.items():
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_TENDON)
        act.set_to_motor()
        act.ctrlrange, act.ctrllimited = [0.0, f_max], mujoco.mjtLimited.mjLIMITED_TRUE


def soft_hand_model(name: str, build, max_force_n: tuple[float, ...], contact_geoms: tuple[str, ...],
                    mass_kg: float, preshape_closure: float = PRESHAPE) -> EffectorModel:
    """A registered soft hand: its actuators are tendon pulls (synergy first), open at no pull and
    closed at the synergy's full pull with any other tendon slack."""
    return EFFECTORS.add(name, EffectorModel(
        name=name, kind=EffectorKind.SOFT, build=build, ctrl_open=(0.0,) * len(max_force_n),
        ctrl_close=(max_force_n[0],) + (0.0,) * (len(max_force_n) - 1), contact_geoms=contact_geoms,
        max_aperture_m=0.11, mass_kg=mass_kg, preshape_closure=preshape_closure))


TIP_GEOMS = tuple(f"{p}_tip" for p in ("th",) + tuple(f.prefix for f in FINGERS))
CONTACT_GEOMS = ("palm",) + tuple(f"th_{link}" for link in THUMB_LINKS) + tuple(
    f"{f.prefix}_{link}" for f in FINGERS for link in FINGER_LINKS)

SOFT_HAND = soft_hand_model("soft-hand", build, (CLOSE_FORCE_N,), CONTACT_GEOMS,
                            PALM_MASS + WRIST_MASS + 5 * sum(LINK_MASS))


def tendon_actuator(m: mujoco.MjModel, tendon_id: int) -> int:
    """The actuator pulling the tendon (in a scene, the arm's joint actuators share the ids)."""
    return next(a for a in range(m.nu) if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_TENDON
                and m.actuator_trnid[a, 0] == tendon_id)


def free_angles(model: mujoco.MjModel, tendon: str, force_n: float) -> dict[int, float]:
    """Joint id -> where each joint the tendon wraps rests when the tendon pulls `force_n` with
    nothing in the way and the other tendons slack: its spring, from its reference angle,
    balances pulley x force, within the joint's range."""
    m = model
    tid = m.tendon(tendon).id
    adr, num = m.tendon_adr[tid], m.tendon_num[tid]
    out = {}
    for k in range(num):
        j, coef = int(m.wrap_objid[adr + k]), float(m.wrap_prm[adr + k])
        stiff, lo, hi = float(m.jnt_stiffness[j]), float(m.jnt_range[j][0]), float(m.jnt_range[j][1])
        ref = float(m.qpos_spring[m.jnt_qposadr[j]])
        out[j] = float(np.clip(coef * force_n / stiff + ref if stiff > 0 else hi, lo, hi))
    return out


def closing_reach_m(model: mujoco.MjModel, tcp_site: int, closures: NDArray, tendon: str = "ee/synergy") -> float:
    """How far past the tool point, along the tool z axis, any part of the soft hand reaches while
    the synergy closes through `closures` with nothing in the way (capsule ends plus radius).

    Computed from the model alone (free_angles)."""
    m = model
    d = mujoco.MjData(m)
    tid = m.tendon(tendon).id
    act = tendon_actuator(m, tid)
    f_max = float(m.actuator_ctrlrange[act, 1])
    geoms = [g for g in range(m.ngeom) if m.body_rootid[m.geom_bodyid[g]] == m.body_rootid[m.site_bodyid[tcp_site]]
             and m.geom_bodyid[g] != 0 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
             and m.body(m.geom_bodyid[g]).name.startswith("ee/")]
    if not geoms:
        raise SceneError("the end-effector has no finger capsules to compute a closing envelope from")
    reach = -np.inf
    for c in np.atleast_1d(closures):
        for j, angle in free_angles(m, tendon, float(c) * f_max).items():
            d.qpos[m.jnt_qposadr[j]] = angle
        mujoco.mj_kinematics(m, d)
        R, p = d.site_xmat[tcp_site].reshape(3, 3), d.site_xpos[tcp_site]
        for g in geoms:
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1]
            for end in (d.geom_xpos[g] + axis, d.geom_xpos[g] - axis):
                reach = max(reach, float((end - p) @ R[:, 2]) + float(m.geom_size[g, 0]))
    return reach


def _pinch_sweep(m: mujoco.MjModel, tendon: str, fractions: NDArray):
    """Per fraction of the pinch tendon's full pull, nothing in the way: (fraction, the data posed
    there, the thumb and index tip ends, their summed radii)."""
    d = mujoco.MjData(m)
    f_max = float(m.actuator_ctrlrange[tendon_actuator(m, m.tendon(tendon).id), 1])
    prefix = tendon.removesuffix("pinch")
    geoms = [m.geom(prefix + name).id for name in ("th_tip", "ff_tip")]
    radii = float(m.geom_size[geoms[0], 0] + m.geom_size[geoms[1], 0])
    for frac in np.atleast_1d(fractions):
        for j, angle in free_angles(m, tendon, float(frac) * f_max).items():
            d.qpos[m.jnt_qposadr[j]] = angle
        mujoco.mj_kinematics(m, d)
        ends = [d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1] for g in geoms]
        yield float(frac), d, ends, radii


def pinch_gaps_m(model: mujoco.MjModel, closures: NDArray, tendon: str = "ee/pinch") -> tuple[float, ...]:
    """The gap between the thumb and index tip pads (negative: past touching) at each pinch
    closure (fraction of the full pull), nothing in the way."""
    return tuple(float(np.linalg.norm(a - b)) - radii for _, _, (a, b), radii in _pinch_sweep(model, tendon, closures))


def pinch_meeting(model: mujoco.MjModel, tcp_site: int, tendon: str = "ee/pinch",
                  steps: int = 60) -> tuple[float, tuple[float, float, float]]:
    """(fraction of the pinch tendon's full pull, point in the tool frame (m)) where the thumb and
    index tips first touch as the pull grows with nothing in the way; the tips' closest ends'
    midpoint. A pull that never brings them together gives the full pull's posture."""
    for frac, d, (a, b), radii in _pinch_sweep(model, tendon, np.linspace(0.0, 1.0, steps + 1)):
        if np.linalg.norm(a - b) <= radii or frac == 1.0:
            R, p = d.site_xmat[tcp_site].reshape(3, 3), d.site_xpos[tcp_site]
            v = R.T @ ((a + b) / 2 - p)
            return frac, (float(v[0]), float(v[1]), float(v[2]))
    raise AssertionError("unreachable: the last step returns")
