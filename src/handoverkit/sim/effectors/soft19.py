"""A second procedural soft hand, "soft-hand-19", with the Pisa/IIT SoftHand's layout.

The SoftHand has 19 joints and one motor. Here: four fingers with a compliant abduction joint
(passive: a spring only, so a finger pushed sideways gives way) and three flexions (MCP, PIP,
DIP), and a thumb with an opposition joint and two flexions: 4 x 4 + 3 = 19 hinges. ONE actuator
pulls a fixed tendon that couples every flexion joint and the thumb's opposition, each with its own
pulley radius (the adaptive synergy): every coupled joint gets radius x force of torque whatever
the others do, so a finger stopped by contact stops while the rest keep closing, and the hand
wraps around objects it was never told the shape of. Springs open it again.

As on the SoftHand, the open thumb lies beside the palm, splayed from the fingers, instead of
pointing out of the palm as the one-synergy hand's pre-opposed thumb does: in the pre-shapes the
soft pipeline uses (synergy 0.35-0.5) the thumb tip reaches 1-2 cm further along the approach than
the fingertips (the one-synergy hand's thumb: about 6 cm), so the fingers touch the giver's hand
about when the thumb does, which is what the soft-handover seed's surface-constrained grasp relies
on ("the robotic fingers first enter in contact with the human hand and then close around the
object by sliding on the human palm").

A second actuator, "pinch", pulls a second tendon over the thumb and the index only: the
thumb-index pinch of the SoftHand 2's second synergy, which the seed's baseline uses ("the thumb
and index fingers of the soft hand are closed avoiding contact with the human palm"). Its pulleys
are chosen so that at half its pull, with nothing in the way, the two tips meet (see PINCH); the
other half squeezes.

Frame, palm, pads and mass as soft.py's hand (its "soft-hand" is the default of every soft
scene; this one is chosen with `--effector soft-hand-19`). Site "tcp" lies between where the closed
fingertips and thumb tip end, 4.5 cm in front of the palm; its z axis is the palm normal (the
approach direction) and its x axis points along the fingers. Actuators, in order: "synergy" and
"pinch", tendon forces in newtons, 0 (open) to CLOSE_FORCE_N / PINCH_FORCE_N (closed).

Joints: th_j0 (thumb opposition), th_j1, th_j2 (thumb MCP and IP flexion); ff/mf/rf/lf_j0
(abduction, passive) and _j1.._j3 (MCP, PIP, DIP flexion) of index, middle, ring and little.
Positive angles close.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from handoverkit.core.geometry import axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.sim.effectors.soft import (
    CLOSE_FORCE_N,
    FINGER_LINKS,
    FLEX,
    LINK_MASS,
    PALM_HALF,
    PALM_MASS,
    PALM_TOP_Z,
    THUMB_LINKS,
    WRIST_MASS,
    SynergyJoint,
    add_tendon_motors,
    capsule_link,
    hinge,
    palm_spec,
    soft_hand_model,
    synergy_hinge,
)

# Between where the closed fingertips and the thumb tip end, 4.5 cm in front of the palm: where a
# small object is caged when the hand closes on it, so the point to put over the object's centre.
TCP_POS = (PALM_HALF[0] + 0.045, 0.015, 0.10)
# The pinch tendon brings the tips together at PINCH_MEET_N; the rest of its pull up to
# PINCH_FORCE_N is what squeezes an object between them (about 10 N at the index tip).
PINCH_MEET_N, PINCH_FORCE_N = 30.0, 60.0


# The fingers' synergy joints are soft.py's (FLEX); the thumb's three close as far as the
# one-synergy hand's four together.
THUMB = (SynergyJoint((0.0, 1.6), 0.012, 1.2), SynergyJoint((0.0, 1.2), 0.018, 0.45), SynergyJoint((0.0, 1.3), 0.010, 0.6))
ABDUCTION_RANGE, ABDUCTION_STIFFNESS = (-0.25, 0.25), 0.4  # rad, Nm/rad: passive and soft


@dataclass(frozen=True)
class _Finger:
    prefix: str
    y: float
    z_drop: float
    lengths: tuple[float, float, float]
    radius: float
    splay: float  # rad about the palm normal at rest, toward +y


FINGERS = (
    _Finger("ff", 0.0285, 0.000, (0.045, 0.026, 0.022), 0.009, 0.06),
    _Finger("mf", 0.0095, -0.002, (0.048, 0.028, 0.023), 0.009, 0.0),
    _Finger("rf", -0.0095, 0.000, (0.045, 0.026, 0.022), 0.0088, -0.05),
    _Finger("lf", -0.0285, 0.006, (0.040, 0.023, 0.020), 0.0082, -0.1),
)
THUMB_LENGTHS, THUMB_RADIUS = (0.045, 0.034, 0.028), 0.0098
THUMB_POS = (0.005, 0.011, 0.06)  # the thumb's base joint, in front of the palm's middle, toward its thumb side
THUMB_SPLAY = 1.36  # rad between the open thumb and the fingers, in the palm plane
# Opposition turns the thumb about this axis (base frame): about the palm's long axis (-z) it
# would swing in front of the palm and turn its pad toward the fingers; tilted toward the palm's
# back and the little finger's side, as the human thumb's carpometacarpal joint is, it also moves
# the tip toward the fingertips, so that thumb and index meet closer to head-on in the pinch.
OPPOSITION_AXIS = (-0.251, -0.730, -0.636)
THUMB_REST_OPPOSITION = 0.85  # rad about OPPOSITION_AXIS at rest

# The pinch synergy: the angle each thumb and index joint reaches at PINCH_MEET_N of pinch pull,
# with nothing in the way, the synergy tendon slack; the pulleys follow from the shared springs.
# Chosen with the opposition axis, the splay and the rest angle by a search over the hand's
# kinematics: tips touching, the two tips moving toward each other as near head-on as this
# thumb allows (144 deg apart), the pinch point as near as possible to the lowest point the
# closing hand sweeps (1.7 cm above it).
PINCH = {"th_j0": 1.6, "th_j1": 0.085, "th_j2": 1.3, "ff_j1": 1.17, "ff_j2": 0.37, "ff_j3": 1.4}


def flexion_joint_names() -> tuple[str, ...]:
    """The joints the synergy tendon wraps, thumb opposition first."""
    return ("th_j0", "th_j1", "th_j2") + tuple(f"{f.prefix}_j{k}" for f in FINGERS for k in (1, 2, 3))


def joint_spec(name: str) -> SynergyJoint:
    if name.startswith("th_"):
        return THUMB[int(name[-1])]
    return FLEX[int(name[-1]) - 1]


def _thumb_rest_frame() -> np.ndarray:
    """Columns x, y, z of the open thumb in base: z along it, x the way it curls, y its flexion axis.

    Flat, the thumb lies in the palm plane THUMB_SPLAY from the fingers and curls toward the palm
    normal; at rest it is turned THUMB_REST_OPPOSITION about the opposition axis."""
    s, c = np.sin(THUMB_SPLAY), np.cos(THUMB_SPLAY)
    flat = np.stack([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]], axis=1)
    return quat_to_matrix(axis_angle_to_quat(OPPOSITION_AXIS, THUMB_REST_OPPOSITION)) @ flat


def build() -> mujoco.MjSpec:
    spec, base = palm_spec(TCP_POS)

    tendon = spec.add_tendon(name="synergy")
    rest = _thumb_rest_frame()
    body = base.add_body(name="th_meta", pos=list(THUMB_POS), quat=list(matrix_to_quat(rest)))
    synergy_hinge(body, tendon, "th_j0", rest.T @ np.asarray(OPPOSITION_AXIS), THUMB[0])
    capsule_link(body, "th_meta", THUMB_LENGTHS[0], THUMB_RADIUS, LINK_MASS[0])
    for k, link in ((1, "prox"), (2, "tip")):
        body = body.add_body(name=f"th_{link}", pos=[0, 0, THUMB_LENGTHS[k - 1]])
        synergy_hinge(body, tendon, f"th_j{k}", (0, 1, 0), THUMB[k])
        capsule_link(body, f"th_{link}", THUMB_LENGTHS[k] - (THUMB_RADIUS if k == 2 else 0), THUMB_RADIUS, LINK_MASS[k])
    for f in FINGERS:
        splay = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(f.splay), -np.sin(f.splay)],
                          [0.0, np.sin(f.splay), np.cos(f.splay)]]).T  # about +x: the tip toward +y
        body = base.add_body(name=f"{f.prefix}_prox", pos=[0, f.y, PALM_TOP_Z - f.z_drop],
                             quat=list(matrix_to_quat(splay)))
        hinge(body, f"{f.prefix}_j0", (1, 0, 0), ABDUCTION_RANGE, ABDUCTION_STIFFNESS)
        for k, link in enumerate(FINGER_LINKS):
            if k > 0:
                body = body.add_body(name=f"{f.prefix}_{link}", pos=[0, 0, f.lengths[k - 1]])
            synergy_hinge(body, tendon, f"{f.prefix}_j{k + 1}", (0, 1, 0), FLEX[k])
            capsule_link(body, f"{f.prefix}_{link}", f.lengths[k] - (f.radius if k == 2 else 0), f.radius, LINK_MASS[k])

    pinch = spec.add_tendon(name="pinch")
    for name, angle in PINCH.items():
        j = joint_spec(name)
        # the pinch tendon alone brings the joint to `angle` at PINCH_MEET_N
        pinch.wrap_joint(name, j.stiffness * angle / PINCH_MEET_N)

    add_tendon_motors(spec, {"synergy": CLOSE_FORCE_N, "pinch": PINCH_FORCE_N})
    return spec


TIP_GEOMS = tuple(f"{p}_tip" for p in ("th",) + tuple(f.prefix for f in FINGERS))
CONTACT_GEOMS = ("palm",) + tuple(f"th_{link}" for link in THUMB_LINKS) + tuple(
    f"{f.prefix}_{link}" for f in FINGERS for link in FINGER_LINKS)

SOFT_HAND_19 = soft_hand_model("soft-hand-19", build, (CLOSE_FORCE_N, PINCH_FORCE_N), CONTACT_GEOMS, PALM_MASS + WRIST_MASS + 5 * sum(LINK_MASS))
