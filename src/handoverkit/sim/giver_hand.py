"""The human giver's hand: kinematics of the Adroit hand (gymnasium-robotics, Apache-2.0, see
assets/giver_hand/LICENSE.md), rebuilt here with a forearm, position-servoed joints and a
procedural human skin (giver_hand_skin.py) in place of Adroit's robot meshes. Adult dimensions:
palm about 9 cm wide, middle finger about 9.6 cm.

Hand frame (the "palm" body): fingers along +z, palm normal along -y, thumb on the +x side
(a right hand). The 21 keypoint sites follow MediaPipe's order (wrist, thumb 1-4, index 5-8,
middle 9-12, ring 13-16, little 17-20) and are ground truth for evaluation only.
"""
from __future__ import annotations

import mujoco

from handoverkit.sim.giver_hand_skin import SKIN_RGBA, dress_hand

FINGERS = {  # name: knuckle position in the palm frame (m)
    "ff": (0.033, 0.0, 0.095),
    "mf": (0.011, 0.0, 0.099),
    "rf": (-0.011, 0.0, 0.095),
}
PHALANGES = (("proximal", 0.045, 0.010, 0.0225), ("middle", 0.025, 0.00805, 0.0125),
             ("distal", 0.026, 0.00705, 0.012))
FLEX_RANGE = (0.0, 1.571)


# What Adroit's knuckle mesh gave each knuckle body (mass, inertia, frame), kept now that the
# mesh is gone so that the dynamics the grasping is tuned on do not change.
KNUCKLE_INERTIAL = dict(mass=0.002693082099136289,
                        inertia=[9.604608033867495e-08, 8.331651169603829e-08, 7.908870313504992e-08],
                        ipos=[-7.984759113680144e-06, 0.00018549587998975802, 0.00028291810930616514],
                        iquat=[0.5203586090415633, 0.8539214375294635, 0.006044237829024444, -0.0029263822395212305])


def _knuckle(parent: mujoco.MjsBody, name: str, pos) -> mujoco.MjsBody:
    body = parent.add_body(name=name, pos=list(pos), explicitinertial=True)
    for key, value in KNUCKLE_INERTIAL.items():
        setattr(body, key, value)
    return body


def _collision(body: mujoco.MjsBody, name: str, **kw) -> None:
    # Collision capsules are hidden (group 3): cameras see the skin only.
    # Skin deforms under a rolling object: condim 6 with rolling friction keeps a ball resting on
    # an open palm, as it does on a real one.
    body.add_geom(name=name, group=3, rgba=[0.9, 0.6, 0.5, 0.0], friction=[1.0, 0.02, 0.006], condim=6,
                  solref=[0.01, 1], **kw)


def _keypoint(body: mujoco.MjsBody, index: int, pos=(0.0, 0.0, 0.0)) -> None:
    body.add_site(name=f"kp{index:02d}", pos=list(pos), size=[0.004, 0, 0], group=5, rgba=[0, 1, 0, 1])


def _finger_chain(parent: mujoco.MjsBody, prefix: str, first_kp: int) -> None:
    """Abduction and three flexion joints; keypoints MCP, PIP, DIP, tip."""
    prox = parent.add_body(name=f"{prefix}proximal")
    prox.add_joint(name=f"{prefix.upper()}J3", axis=[0, 1, 0], range=[-0.436, 0.436], damping=0.1, armature=0.001)
    body, kp = prox, first_kp
    for i, (part, _length, radius, half) in enumerate(PHALANGES):
        if i > 0:
            body = body.add_body(name=f"{prefix}{part}", pos=[0, 0, PHALANGES[i - 1][1] if i == 1 else 0.025])
        body.add_joint(name=f"{prefix.upper()}J{2 - i}", axis=[1, 0, 0], range=list(FLEX_RANGE),
                       damping=0.05, armature=0.001)
        body.inertia = [1e-5, 1e-5, 1e-5]
        body.mass = 0.012
        body.explicitinertial = True
        _collision(body, f"{prefix}{part}_c", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, half, 0],
                   pos=[0, 0, half])
        _keypoint(body, kp + i)
    _keypoint(body, kp + 3, (0, 0, 0.026))


def _thumb(palm: mujoco.MjsBody) -> None:
    base = palm.add_body(name="thbase", pos=[0.034, -0.009, 0.029], quat=[0.923956, 0, 0.382499, 0])
    base.add_joint(name="THJ4", axis=[0, 0, -1], range=[-1.047, 1.047], damping=0.1)
    base.mass, base.inertia, base.explicitinertial = 0.01, [1e-5] * 3, True
    _keypoint(base, 1)
    prox = base.add_body(name="thproximal")
    prox.add_joint(name="THJ3", axis=[1, 0, 0], range=[0, 1.309], damping=0.1)
    prox.mass, prox.inertia, prox.explicitinertial = 0.016, [1e-5] * 3, True
    _collision(prox, "thproximal_c", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.013, 0.019, 0], pos=[0, 0, 0.019])
    hub = prox.add_body(name="thhub", pos=[0, 0, 0.038])
    hub.add_joint(name="THJ2", axis=[1, 0, 0], range=[-0.262, 0.262], damping=0.1)
    hub.mass, hub.inertia, hub.explicitinertial = 0.002, [1e-5] * 3, True
    _keypoint(hub, 2)
    mid = hub.add_body(name="thmiddle")
    mid.add_joint(name="THJ1", axis=[0, 1, 0], range=[-0.524, 0.524], damping=0.1)
    mid.mass, mid.inertia, mid.explicitinertial = 0.016, [1e-5] * 3, True
    _collision(mid, "thmiddle_c", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.011, 0.016, 0], pos=[0, 0, 0.016])
    dist = mid.add_body(name="thdistal", pos=[0, 0, 0.032])
    dist.add_joint(name="THJ0", axis=[0, 1, 0], range=[-1.571, 0], damping=0.1)
    dist.mass, dist.inertia, dist.explicitinertial = 0.016, [1e-5] * 3, True
    _collision(dist, "thdistal_c", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.00918, 0.013, 0], pos=[0, 0, 0.013])
    _keypoint(dist, 3)
    _keypoint(dist, 4, (0, 0, 0.0275))


def build_giver_hand() -> mujoco.MjSpec:
    """A mocap-driven forearm ("root", at the wrist) with the hand on two wrist joints."""
    spec = mujoco.MjSpec()
    spec.modelname = "giver_hand"
    spec.compiler.degree = False  # every angle here is in radians
    root = spec.worldbody.add_body(name="root", mocap=True)
    root.add_geom(name="forearm", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.032, 0.12, 0],
                  pos=[0, 0, -0.135], rgba=list(SKIN_RGBA), friction=[1, 0.02, 0.001])
    root.add_geom(name="sleeve", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.042, 0.1, 0],
                  pos=[0, 0, -0.33], rgba=[0.2, 0.3, 0.55, 1], contype=0, conaffinity=0)
    wrist = root.add_body(name="wrist")
    wrist.add_joint(name="WRJ1", axis=[0, 1, 0], range=[-0.524, 0.175], damping=0.5, armature=0.005)
    wrist.mass, wrist.inertia, wrist.explicitinertial = 0.3, [1e-3] * 3, True
    palm = wrist.add_body(name="palm", pos=[0, 0, 0.034])
    palm.add_joint(name="WRJ0", axis=[1, 0, 0], range=[-0.785, 0.611], damping=0.5, armature=0.005)
    palm.mass, palm.inertia, palm.explicitinertial = 0.3, [1e-3] * 3, True
    _collision(palm, "palm_c0", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.032, 0.0111, 0.049], pos=[0.011, 0, 0.038])
    _collision(palm, "palm_c1", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.011, 0.0111, 0.025], pos=[-0.032, 0, 0.014])
    palm.add_site(name="palm_center", pos=[0.011, -0.0111, 0.05], size=[0.005, 0, 0], group=5)
    _keypoint(palm, 0)
    for finger, first_kp in (("ff", 5), ("mf", 9), ("rf", 13)):
        knuckle = _knuckle(palm, f"{finger}knuckle", FINGERS[finger])
        _finger_chain(knuckle, finger, first_kp)
    meta = palm.add_body(name="lfmetacarpal", pos=[-0.017, 0, 0.044])
    meta.add_joint(name="LFJ4", axis=[0.570977, 0, 0.820966], range=[0, 0.698], damping=0.1)
    meta.mass, meta.inertia, meta.explicitinertial = 0.075, [1e-5] * 3, True
    _collision(meta, "lfmetacarpal_c", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.0095, 0.0111, 0.025], pos=[-0.0165, 0, 0.01])
    lknuckle = _knuckle(meta, "lfknuckle", [-0.017, 0, 0.044])
    _finger_chain(lknuckle, "lf", 17)
    _thumb(palm)
    dress_hand(spec)
    for joint in spec.joints:
        kp = 8.0 if joint.name.startswith("WR") else 0.6
        spec.add_actuator(name=f"A_{joint.name}", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[kp] + [0] * 9,
                          biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0, -kp, -0.05 * kp] + [0] * 7,
                          ctrlrange=list(joint.range), ctrllimited=True)
    return spec
