""""soft-hand-iit": the Pisa/IIT SoftHand as its public description gives it.

Source: the hand's ROS/Gazebo description, CentroEPiaggio/pisa-iit-soft-hand (BSD-3-Clause),
`soft_hand_description/model/soft_hand.urdf.xacro` (kinematics, right hand),
`soft_hand.inertia.xacro` (masses), `soft_hand.transmission.xacro` and
`gazebo_ros_soft_hand/include/adaptive_transmission/` (the adaptive synergy), `soft_hand.gazebo.xacro`
(contacts) and the repository's README (the closed posture). Only numbers are taken from them;
this is a new MjSpec model.

What is the real hand's:
- Frames and link lengths. The palm frame sits 53.5 mm above the hand's base (x 2 mm, y 7 mm off
  its axis); in it the knuckles (abduction joints) of index, middle, ring and little are at z =
  93.7, 100.7, 93.7, 83.7 mm, y = 19.5, 0, -19.5, -39 mm, 3.3 mm behind the fingers' plane, each
  splayed by the file's rpy, and the thumb's knuckle at (5.7, 29.6, 55.3) mm. Every finger joint
  is a **rolling joint modelled as two revolute halves** 13 mm apart, 0-45 deg each (0-90 deg a
  joint), 9 mm from the previous joint's second half; the thumb's knuckle is 22.5 mm long and
  its flexion axis rolled 0.427 rad. Abduction -30..30 deg, thumb abduction 0..90 deg. With the
  base frame of every hand here the file's palm frame already agrees: fingers along +z, closing
  toward +x, the thumb on +y.
- The two halves of a rolling joint are coupled by a MuJoCo joint equality (second half = first),
  so that a contact on either side cannot split them, and the tendon wraps both with the same
  pulley, as the file's synergy drives both halves with the same multiplier.
- **The adaptive synergy** as `AdaptiveSynergyTransmission` computes it: joint torque = R_i x
  actuator torque - E_i q_i. Here a fixed tendon with pulley radius PULLEY_M x R_i at every joint
  and a spring E_i at each: one motor pulls it with a force, so a finger stopped by an object
  stops and the others close on (the adaptive property). The synergy vector R from the files:
  flexion 1.0 at every half, thumb abduction 1.3 (its elasticity 0.5, so it leads the closure),
  abduction of index / middle / ring / little -0.2 / 0 / 0.2 / 0.4 (the fingers converge).
- Masses: palm 228 g, knuckles 9 g, phalanges 5 g, fingertips 10 g (the inertia file's grams; it
  scales them by 10 for Gazebo's sake, "I couldn't make the simulation work with realistic
  values": this model uses the grams). 0.368 kg of hand on a 0.05 kg base.
- Pads: the Gazebo file's mu = 500 means "never slides"; here a friction coefficient of 1.2
  (silicone on skin is about 1-2) with torsional and rolling friction, and MuJoCo's default contact
  time constant, condim 4.

Deviations, and why:
- Collision shapes are capsules along each link (radius 8.5 mm: the meshes are 14 mm wide and
  18-19 mm thick) and a box palm (the palm mesh's 36.5 x 91.1 x 84.8 mm bounding box): the STL
  meshes are not vendored, and capsules give MuJoCo smooth, cheap contacts. Each rolling joint's
  13 mm middle is a capsule of 2 g taken from the phalanx after it, because the file's massless
  "fake" links cannot move in MuJoCo.
- Closing order: the file gives every flexion joint the same elasticity (1.0), so in free air
  every half closes in proportion; the springs here are set so that, at the full pull, each
  joint would balance BALANCE x its angle in the README's closed posture (per half: inner 0.7,
  middle 0.5, outer 0.6 rad; thumb abduction 1.5, inner 0.7, outer 0.6), clipped at the joint's
  45 deg stop. The README posture gives the order (inner, then outer, then middle) and BALANCE
  > 1 keeps a pull in reserve at the stops: a finger stopped by an object at 80 % of its free
  angle still pushes with 50 % of its tendon torque instead of the 20 % of springs that balance
  the pull exactly where the finger stops (soft.py's hand, 7 N on a 5 cm cylinder).
- The motor pulls the tendon with a force (the interface of every soft hand here; the pipelines
  ramp it over 1 s, standing for the SoftHand's current-limited position control): the files give
  the transmission's ratios (actuator reduction 4.5) but no motor torque, so CLOSE_FORCE_N is
  chosen for the grasp force that `scripts/soft_hand_figures.py` prints.
- The second synergy "pinch" is not the SoftHand's (it has one motor): it is the SoftHand 2's
  second, thumb-index synergy, which the soft-handover seed's baseline needs ("the thumb and index
  fingers of the soft hand are closed avoiding contact with the human palm"). Its pulleys bring
  thumb and index tips together at PINCH_MEET_N with the other fingers open (PINCH:
  `scripts/soft_iit_pinch_search.py`, a search over this hand's kinematics for tips that touch
  with the pinch point as low as it can be: on the way no link sweeps more than 0.9 cm, about a
  pad's radius, deeper than where the tips meet, which they do 89 deg apart, like tweezers;
  tips meeting head-on, 133 deg, sweep 1.6 cm deeper and took fewer of the baseline's small
  objects); the rest of its pull squeezes.
- The base (round base and flange) is a 48 mm cylinder of 50 g: the Panda adapter the seed used is
  a separate accessory in the files; the KUKA coupler and clamp of the default description are
  left out.

Site "tcp": where a wrapped 5 cm object's centre sits, 2.5 cm in front of the palm just below
the finger roots; z axis the palm normal (the approach direction), x along the fingers, as every
soft hand's. Actuators, in order: "synergy" and "pinch", tendon forces in newtons, 0 (open) to
CLOSE_FORCE_N / PINCH_FORCE_N (closed).

Joints: th_j0 (thumb abduction), th_j1/th_j1m, th_j2/th_j2m (the halves of the thumb's two rolling
joints); ff/mf/rf/lf_j0 (abduction) and _j1/_j1m, _j2/_j2m, _j3/_j3m (the halves of the three
rolling joints). Positive angles close. 33 hinges, 19 independent joints.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from handoverkit.core.geometry import axis_angle_to_quat, euler_xyz_to_quat
from handoverkit.sim.effectors.soft import (
    DARK,
    HAND_CONAFFINITY,
    HAND_CONTYPE,
    LIGHT,
    TCP_QUAT,
    add_tendon_motors,
    hinge,
    soft_hand_model,
)

PALM_ORIGIN = (0.002, 0.00695, 0.0535)
HALF_MAX = np.pi / 4  # each half of a rolling joint
HALF_GAP_M = 0.013  # between the two halves of a rolling joint
LINK_M = 0.009  # from a rolling joint's second half to the next joint (knuckle, phalanges)
THUMB_KNUCKLE_M = (0.0225, -0.0033, 0.0)
THUMB_INNER_ROLL = 0.42662757656587236
TIP_M = 0.024  # the fingertip pad past its last half joint (the mesh: 32 mm, centre of mass at 10 mm)
RADIUS_M = 0.0085
PALM_BOX = ((-0.004, -0.0068, 0.0375), (0.015, 0.04555, 0.0424))  # centre, half sizes (palm frame)
BASE_H, BASE_MASS = 0.048, 0.05
MASS = {"palm": 0.228, "knuckle": 0.009, "phalanx": 0.005, "tip": 0.010}
ROLL_MASS = 0.002

PAD_FRICTION = (1.2, 0.01, 0.0001)
PAD_SOLREF, PAD_SOLIMP = (0.02, 1.0), (0.9, 0.95, 0.003, 0.5, 2.0)

CLOSE_FORCE_N = 60.0
PULLEY_M = 0.006  # x the synergy vector's entry
BALANCE = 1.6
CLOSED = {"j1": 0.7, "j2": 0.5, "j3": 0.6}
THUMB_CLOSED = {"j0": 1.5, "j1": 0.7, "j2": 0.6}
THUMB_ABD_R = 1.3
ABD_SPRING = 0.3  # Nm/rad, the middle finger's abduction (no synergy there): a passive spring

TCP_POS = (0.042, 0.005, 0.135)
PINCH_MEET_N, PINCH_FORCE_N = 30.0, 60.0
# per half joint, at PINCH_MEET_N with the synergy slack (see the module docstring)
PINCH = {"th_j0": 0.84, "th_j1": 0.47, "th_j2": 0.10, "ff_j1": 0.52, "ff_j2": 0.01, "ff_j3": 0.58}


@dataclass(frozen=True)
class _Finger:
    prefix: str
    pos: tuple[float, float, float]  # knuckle, palm frame
    rpy: tuple[float, float, float]  # the file's, fixed axes
    abd_r: float  # the synergy vector's abduction entry (rad at full synergy)


FINGERS = (
    _Finger("ff", (-0.0033, 0.0195, 0.0936994), (np.pi / 2, -1.4835299330931884, np.pi / 2), -0.2),
    _Finger("mf", (-0.0033, 0.0, 0.100699), (np.pi, -np.pi / 2, 0.0), 0.0),
    _Finger("rf", (-0.0033, -0.0195, 0.0936994), (-np.pi / 2, -1.5184364298870514, -np.pi / 2), 0.2),
    _Finger("lf", (-0.0033, -0.039, 0.0836994), (-np.pi / 2, -1.4835299330931884, -np.pi / 2), 0.4),
)
THUMB_POS, THUMB_RPY = (0.00566972, 0.0296160, 0.0553140), (0.0, -0.38397275793662144, np.pi / 2)
ABD_RANGE, THUMB_ABD_RANGE, HALF_RANGE = (-np.pi / 6, np.pi / 6), (0.0, np.pi / 2), (0.0, HALF_MAX)
FLEX_AXIS = (0.0, -1.0, 0.0)
LINKS = (("j1", "prox", LINK_M, MASS["phalanx"]), ("j2", "mid", LINK_M, MASS["phalanx"]), ("j3", "tip", TIP_M, MASS["tip"]))
THUMB_LINKS = (("j1", "prox", LINK_M, MASS["phalanx"]), ("j2", "tip", TIP_M, MASS["tip"]))


def _synergy_joint(body, tendon, name: str, axis, joint_range, r: float, balance_rad: float) -> None:
    """A sprung joint on the synergy tendon: pulley PULLEY_M x r, balancing the full pull at `balance_rad`."""
    pulley = PULLEY_M * r
    hinge(body, name, axis, joint_range, abs(pulley) * CLOSE_FORCE_N / balance_rad)
    tendon.wrap_joint(name, pulley)


def _pad(body: mujoco.MjsBody, name: str, to, mass: float, rgba=LIGHT) -> None:
    """A capsule from the body's origin to `to`, its z axis pointing there (a `fromto` capsule's may
    point back, and the pinch and reach computations take the +z end as the tip)."""
    to = np.asarray(to, dtype=float)
    length = float(np.linalg.norm(to))
    axis = np.cross([0.0, 0.0, 1.0], to / length)
    quat = axis_angle_to_quat(axis, float(np.arccos(np.clip(to[2] / length, -1.0, 1.0)))) if np.linalg.norm(axis) > 1e-9 \
        else np.array([1.0, 0.0, 0.0, 0.0])
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, pos=list(to / 2), quat=list(quat),
                  size=[RADIUS_M, length / 2, 0], mass=mass, rgba=list(rgba), contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY, condim=4,
                  priority=1, friction=list(PAD_FRICTION), solref=list(PAD_SOLREF), solimp=list(PAD_SOLIMP))


def _rolling_joint(spec, parent, tendon, prefix: str, j: str, pos, quat, closed_rad: float, link: str,
                   length_m: float, mass_kg: float) -> mujoco.MjsBody:
    """Two revolute halves HALF_GAP_M apart, held equal, then the link after them; returns the link."""
    middle = parent.add_body(name=f"{prefix}_{j}_roll", pos=list(pos), quat=list(quat))
    _synergy_joint(middle, tendon, f"{prefix}_{j}", FLEX_AXIS, HALF_RANGE, 1.0, BALANCE * closed_rad)
    _pad(middle, f"{prefix}_{j}_roll", (HALF_GAP_M, 0, 0), ROLL_MASS)
    body = middle.add_body(name=f"{prefix}_{link}", pos=[HALF_GAP_M, 0, 0])
    _synergy_joint(body, tendon, f"{prefix}_{j}m", FLEX_AXIS, HALF_RANGE, 1.0, BALANCE * closed_rad)
    _pad(body, f"{prefix}_{link}", (length_m, 0, 0), mass_kg - ROLL_MASS)
    eq = spec.add_equality(name=f"{prefix}_{j}_rolling", type=mujoco.mjtEq.mjEQ_JOINT, name1=f"{prefix}_{j}m",
                           name2=f"{prefix}_{j}")
    eq.data[:5] = [0.0, 1.0, 0.0, 0.0, 0.0]
    return body


def build() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "soft_hand_iit"
    spec.compiler.degree = False
    base = spec.worldbody.add_body(name="base")
    base.add_geom(name="wrist", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=[0, 0, BASE_H / 2], size=[0.03, BASE_H / 2, 0],
                  mass=BASE_MASS, rgba=list(DARK), contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY)
    centre, half = PALM_BOX
    base.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(np.add(PALM_ORIGIN, centre)), size=list(half),
                  mass=MASS["palm"], rgba=list(DARK), condim=4, priority=1, friction=list(PAD_FRICTION),
                  solref=list(PAD_SOLREF), solimp=list(PAD_SOLIMP), contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY)
    base.add_site(name="tcp", pos=list(TCP_POS), quat=list(TCP_QUAT), size=[0.005, 0, 0], rgba=[1, 0.2, 0.2, 0.5])

    tendon = spec.add_tendon(name="synergy")
    for f in FINGERS:
        knuckle = base.add_body(name=f"{f.prefix}_knuckle", pos=list(np.add(PALM_ORIGIN, f.pos)),
                                quat=list(euler_xyz_to_quat(*f.rpy)))
        if f.abd_r == 0.0:
            hinge(knuckle, f"{f.prefix}_j0", (0, 0, 1), ABD_RANGE, ABD_SPRING)
        else:
            _synergy_joint(knuckle, tendon, f"{f.prefix}_j0", (0, 0, 1), ABD_RANGE, f.abd_r / HALF_MAX, abs(f.abd_r))
        _pad(knuckle, f"{f.prefix}_knuckle", (LINK_M, 0, 0), MASS["knuckle"], DARK)
        body = knuckle
        for j, link, length, mass in LINKS:
            body = _rolling_joint(spec, body, tendon, f.prefix, j, (LINK_M, 0, 0), (1, 0, 0, 0), CLOSED[j], link, length, mass)

    knuckle = base.add_body(name="th_knuckle", pos=list(np.add(PALM_ORIGIN, THUMB_POS)), quat=list(euler_xyz_to_quat(*THUMB_RPY)))
    _synergy_joint(knuckle, tendon, "th_j0", (0, 0, -1), THUMB_ABD_RANGE, THUMB_ABD_R, BALANCE * THUMB_CLOSED["j0"])
    _pad(knuckle, "th_knuckle", THUMB_KNUCKLE_M, MASS["knuckle"], DARK)
    body = knuckle
    for (j, link, length, mass), pos, quat in zip(THUMB_LINKS, (THUMB_KNUCKLE_M, (LINK_M, 0, 0)),
                                                  (euler_xyz_to_quat(THUMB_INNER_ROLL, 0, 0), (1, 0, 0, 0))):
        body = _rolling_joint(spec, body, tendon, "th", j, pos, quat, THUMB_CLOSED[j], link, length, mass)

    pinch = spec.add_tendon(name="pinch")
    for j in spec.joints:
        first = j.name.rstrip("m")
        if first in PINCH:
            pinch.wrap_joint(j.name, j.stiffness[0] * PINCH[first] / PINCH_MEET_N)

    add_tendon_motors(spec, {"synergy": CLOSE_FORCE_N, "pinch": PINCH_FORCE_N})
    return spec


def _links(prefix: str, links) -> tuple[str, ...]:
    return (f"{prefix}_knuckle",) + tuple(n for j, link, _, _ in links for n in (f"{prefix}_{j}_roll", f"{prefix}_{link}"))


CONTACT_GEOMS = ("palm",) + _links("th", THUMB_LINKS) + tuple(g for f in FINGERS for g in _links(f.prefix, LINKS))
TIP_GEOMS = tuple(f"{p}_tip" for p in ("th",) + tuple(f.prefix for f in FINGERS))
HAND_MASS_KG = MASS["palm"] + 5 * MASS["knuckle"] + 4 * (2 * MASS["phalanx"] + MASS["tip"]) + MASS["phalanx"] + MASS["tip"]

# The same pre-shape as soft-hand's, each joint at 35 % of its closed angle: the full pull takes the
# joints to BALANCE x their closed angles, so the pull's fraction is 0.35 / BALANCE.
PRESHAPE = 0.35 / BALANCE

SOFT_HAND_IIT = soft_hand_model("soft-hand-iit", build, (CLOSE_FORCE_N, PINCH_FORCE_N), CONTACT_GEOMS,
                                HAND_MASS_KG + BASE_MASS, preshape_closure=PRESHAPE)
