"""A parallel-jaw gripper with the dimensions and grip force of the Franka Hand.

Built procedurally so that its collision geometry is simple boxes: 8 cm stroke, 70 N continuous
grip force (35 N a finger), fingers coupled by an equality so that one actuator drives both and
the jaws centre themselves on the object as a real self-centring gripper does.
"""
from __future__ import annotations

import mujoco

from handoverkit.sim.effectors.base import EFFECTORS, EffectorKind, EffectorModel

STROKE_M = 0.04  # per finger
GRIP_FORCE_N = 70.0
# The Franka Hand closes at about 0.05 m/s a finger (assumed from libfranka's gripper speeds of up
# to 0.1 m/s of width). A finger's slide damping of grip force / speed keeps the saturated servo at
# that speed (the actuator's 35 N drives both coupled fingers, so each damps half of it): the jaw
# meets a finger in its way at 5 cm/s instead of at the metre a second the servo reached before.
FINGER_SPEED_MPS = 0.05
FINGER_DAMPING_NS_M = GRIP_FORCE_N / 2 / (2 * FINGER_SPEED_MPS)
PALM_HALF_M = (0.022, 0.09, 0.03)
FINGER_HALF_M = (0.01, 0.007, 0.027)
PAD_HALF_M = (0.009, 0.003, 0.01)
FINGER_BASE_Z_M = 2 * PALM_HALF_M[2]


def _finger(palm: mujoco.MjsBody, side: str, sign: float) -> None:
    body = palm.add_body(name=f"{side}_finger", pos=[0, 0, FINGER_BASE_Z_M])
    body.add_joint(name=f"{side}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, -sign, 0],
                   range=[0, STROKE_M], damping=FINGER_DAMPING_NS_M, armature=0.1)
    # The finger sits at the outer end of its stroke when the joint is at zero (open).
    y_open = sign * (STROKE_M + PAD_HALF_M[1] * 2 + FINGER_HALF_M[1])
    body.add_geom(name=f"{side}_finger", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(FINGER_HALF_M),
                  pos=[0, y_open, FINGER_HALF_M[2]], rgba=[0.25, 0.25, 0.27, 1], mass=0.05)
    body.add_geom(name=f"{side}_pad", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PAD_HALF_M),
                  pos=[0, y_open - sign * (FINGER_HALF_M[1] + PAD_HALF_M[1]), 2 * FINGER_HALF_M[2] - PAD_HALF_M[2]],
                  rgba=[0.1, 0.1, 0.1, 1], friction=[1.5, 0.02, 0.001], condim=4,
                  solref=[0.01, 1], solimp=[0.95, 0.99, 0.001, 0.5, 2], mass=0.01)


def build_parallel_jaw() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "parallel_jaw"
    spec.compiler.degree = False
    base = spec.worldbody.add_body(name="base")
    base.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PALM_HALF_M),
                  pos=[0, 0, PALM_HALF_M[2]], rgba=[0.93, 0.93, 0.95, 1], mass=0.6)
    _finger(base, "left", 1.0)
    _finger(base, "right", -1.0)
    tcp_z = FINGER_BASE_Z_M + 2 * FINGER_HALF_M[2] - PAD_HALF_M[2]
    base.add_site(name="tcp", pos=[0, 0, tcp_z], size=[0.005, 0.005, 0.005], rgba=[1, 0, 0, 0], group=4)
    spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1="right_slide", name2="left_slide",
                      data=[0, 1, 0, 0, 0] + [0] * 7, solref=[0.005, 1])
    # Position servo whose force saturates at the rated grip force: closing on an object
    # squeezes with that force, closing on nothing goes to the end stop.
    spec.add_actuator(name="grip", target="left_slide", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                      gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[5000] + [0] * 9,
                      biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0, -5000, -100] + [0] * 7,
                      ctrlrange=[0, STROKE_M], ctrllimited=True,
                      forcerange=[-GRIP_FORCE_N / 2, GRIP_FORCE_N / 2], forcelimited=True)
    return spec


EFFECTORS.add("parallel-jaw", EffectorModel(
    name="parallel-jaw", kind=EffectorKind.PARALLEL_JAW, build=build_parallel_jaw,
    ctrl_open=(0.0,), ctrl_close=(STROKE_M,),
    contact_geoms=("left_pad", "right_pad", "left_finger", "right_finger"),
    max_aperture_m=2 * STROKE_M, mass_kg=0.72))
