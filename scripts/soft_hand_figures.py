"""The simulated soft hands' figures: size, finger lengths, mass, closing time and grasp force.

    .venv/bin/python scripts/soft_hand_figures.py [soft-hand soft-hand-19 soft-hand-iit]

Each hand is built alone (its base fixed in the world, gravity on) from its registered model:
- finger lengths: from each finger's first flexion joint to the far end of its tip pad, open;
- closing time: the synergy tendon pulled from open to its full force in one step, nothing in the
  way; the time until every synergy joint has covered 95 % of the way to where it settles after
  2 s (the pipelines ramp the pull over `close_duration_s`, 1 s, which stands for the SoftHand's
  motor; this is the hand's own mechanical response);
- joints: the hinges less those an equality ties to another (soft-hand-iit's rolling joints are
  two halves each);
- grasp force: a fixed 5 cm cylinder (10 cm long, along the palm's width) centred on the tool
  point, the pull ramped to full over 1 s as the pipelines do; the summed normal force of the
  hand on it and the number of links touching it 1 s after the full pull; the same for a 2 cm
  cylinder (a marker, Smarties) at the tool point;
- pinch force (hands with a "pinch" tendon): the 2 cm cylinder where thumb and index tips meet
  (soft.pinch_meeting), the pinch pull ramped to full over 1 s, the synergy slack.

A last row gives the Pisa/IIT SoftHand's figures from its public description
(CentroEPiaggio/pisa-iit-soft-hand: joints, link masses, the joint chain's lengths); what those
files and the soft-handover seed do not give is "-".
"""
from __future__ import annotations

import argparse
import sys

import mujoco
import numpy as np

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.core.errors import HandoverkitError
from handoverkit.sim.effectors import EFFECTORS, EffectorKind
from handoverkit.sim.effectors.soft import free_angles, pinch_meeting, tendon_actuator

TIMESTEP_S = 0.002


# The published Pisa/IIT SoftHand, from soft_hand.urdf.xacro and soft_hand.inertia.xacro: 19 joints
# (the 14 finger joints rolling, as two halves each); masses in grams (palm 228, knuckles 9,
# phalanges 5, fingertips 10); from the first flexion joint the joint chain is 13 + 9 + 13 + 9 +
# 13 mm (thumb 13 + 9 + 13) and the fingertip mesh 32 mm long, so at most 8.9 cm (thumb 6.7 cm).
PUBLISHED = "| Pisa/IIT SoftHand (its description) | 19 | 0.37 | <= 6.7 / 8.9 / 8.9 / 8.9 / 8.9 | - | - | - | - | - | - |"


def _hand(name: str, probe_radius_m: float | None = None, pinch: bool = False) -> mujoco.MjModel:
    spec = EFFECTORS.get(name).build()
    spec.option.timestep = TIMESTEP_S
    if probe_radius_m is not None:
        # the tool point is where the hand's cage holds a wrapped object (the pinch point where the
        # pinch holds one); a static cylinder there, its axis along the palm's width (the tool y axis)
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        tcp = model.site("tcp").id
        pos, R = data.site_xpos[tcp].copy(), data.site_xmat[tcp].reshape(3, 3)
        if pinch:
            pos = pos + R @ np.asarray(pinch_meeting(model, tcp, tendon="pinch")[1])
        quat = np.zeros(4)
        axis_to_y = np.column_stack([R[:, 0], R[:, 2], -R[:, 1]])  # z of the cylinder along tool y
        mujoco.mju_mat2Quat(quat, axis_to_y.reshape(-1))
        spec.worldbody.add_geom(name="probe", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=pos.tolist(),
                                quat=quat.tolist(), size=[probe_radius_m, 0.05, 0], contype=1, conaffinity=2, condim=4)
    return spec.compile()


def independent_joints(m: mujoco.MjModel) -> int:
    hinges = sum(1 for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE)
    return hinges - sum(1 for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT)


def finger_lengths_m(m: mujoco.MjModel) -> dict[str, float]:
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    out = {}
    for j in range(m.njnt):
        name = m.joint(j).name
        if not name.endswith("_j1"):
            continue
        prefix = name[:-3]
        tip = m.geom(f"{prefix}_tip").id
        half = d.geom_xmat[tip].reshape(3, 3)[:, 2] * m.geom_size[tip, 1]  # a fromto capsule's z may point back
        reach = max(np.linalg.norm(d.geom_xpos[tip] + sign * half - d.xanchor[j]) for sign in (1.0, -1.0))
        out[prefix] = float(reach + m.geom_size[tip, 0])
    return out


def closing_time_s(m: mujoco.MjModel) -> float:
    d = mujoco.MjData(m)
    act = tendon_actuator(m, m.tendon("synergy").id)
    final = free_angles(m, "synergy", float(m.actuator_ctrlrange[act, 1]))
    joints = [j for j, angle in final.items() if angle > 0.05]
    adr = [m.jnt_qposadr[j] for j in joints]
    d.ctrl[act] = m.actuator_ctrlrange[act, 1]
    trace = []
    for _ in range(int(2.0 / TIMESTEP_S)):
        mujoco.mj_step(m, d)
        trace.append(d.qpos[adr].copy())
    q = np.array(trace)
    settled = q[-1]
    done = np.all(q >= 0.95 * settled, axis=1)
    first = int(np.argmax(done)) if done.any() else len(q) - 1
    return (first + 1) * TIMESTEP_S


def grasp_force(m: mujoco.MjModel, tendon: str = "synergy") -> tuple[float, int]:
    d = mujoco.MjData(m)
    act = tendon_actuator(m, m.tendon(tendon).id)
    f_max = float(m.actuator_ctrlrange[act, 1])
    probe = m.geom("probe").id
    for k in range(int(2.0 / TIMESTEP_S)):
        d.ctrl[act] = f_max * min(1.0, (k + 1) * TIMESTEP_S / 1.0)
        mujoco.mj_step(m, d)
    force, links = 0.0, set()
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if probe in (c.geom1, c.geom2):
            mujoco.mj_contactForce(m, d, i, f6)
            force += abs(float(f6[0]))
            links.add(int(c.geom2 if c.geom1 == probe else c.geom1))
    return force, len(links)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("hands", nargs="*", default=["soft-hand", "soft-hand-19", "soft-hand-iit"], help="registered soft hands")
    args = ap.parse_args(argv)
    try:
        for name in args.hands:
            if EFFECTORS.get(name).kind is not EffectorKind.SOFT:
                raise HandoverkitError(f"{name!r} is not a soft hand; soft hands: "
                                       + ", ".join(n for n in EFFECTORS.names() if EFFECTORS.get(n).kind is EffectorKind.SOFT))
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("| hand | joints | mass (kg) | finger lengths, thumb / index / middle / ring / little (cm) | closing time, "
          "free (s) | grasp force on a 5 cm cylinder (N) | links touching it | on a 2 cm cylinder (N) | links "
          "touching it | pinch force on a 2 cm cylinder (N) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.hands:
        model = _hand(name)
        lengths = finger_lengths_m(model)
        order = [p for p in ("th", "ff", "mf", "rf", "lf") if p in lengths]
        force, links = grasp_force(_hand(name, 0.025))
        small, small_links = grasp_force(_hand(name, 0.01))
        has_pinch = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "pinch") >= 0
        pinch = f"{grasp_force(_hand(name, 0.01, pinch=True), 'pinch')[0]:.1f}" if has_pinch else "-"
        print(f"| {name} | {independent_joints(model)} | {EFFECTORS.get(name).mass_kg:.2f} | "
              f"{' / '.join(f'{100 * lengths[p]:.1f}' for p in order)} | {closing_time_s(model):.3f} | "
              f"{force:.1f} | {links} | {small:.1f} | {small_links} | {pinch} |")
    print(PUBLISHED)
    return 0


if __name__ == "__main__":
    sys.exit(main())
