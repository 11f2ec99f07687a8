"""Grasp search for the oracle: parallel-jaw grasps scored on the ground-truth geometry.

Candidates are tool poses (approach axis z, closing axis y, the tool centre point between the
pads). Each is checked on exact geometry, never on a learned model: rays against the object's
primitives find where the pads would touch it (so the jaws can be centred on it and the contact
normals compared with the closing axis), and signed distances between the gripper's collision
boxes and the giver's collision capsules tell whether the jaws, open for the approach or closed
on the object, keep clear of the giver. Only ground truth the simulator has is used; that is what
makes this an oracle.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.control.motion import PoseLine
from handoverkit.core.geometry import Pose, matrix_to_quat
from handoverkit.sim.config import GiverConfig, HoldType
from handoverkit.sim.world import SimWorld

PAD_CLEARANCE_M = 0.008  # each jaw clears the object by this much while it slides over it
MIN_PAD_CLEARANCE_M = 0.003  # for objects that nearly fill the stroke
HUMAN_CLEARANCE_M = 0.005  # the jaws keep at least this far from the giver's palm and arm
# A fingertip may be brushed (it yields; the force limit still holds) but not pressed into.
FINGER_TOUCH_M = -0.003
PALM_CLEARANCE_M = 0.003  # the object must not reach the gripper's palm
OBJECT_CLEARANCE_M = 0.002  # nor touch the open jaws on the way in
MIN_PAD_DEPTH_M = 0.012  # the pads reach at least this far over the object's front
MAX_PAD_DEPTH_M = 0.034  # deeper, the object would hit the gripper's palm
MAX_CONTACT_ANGLE_RAD = np.radians(30)  # contact normals this far off the closing axis squeeze it out
APPROACH_CHECKS_M = (0.02, 0.05, 0.10)  # tool poses back along the approach that must be clear too
RAY_START_M = 0.08
MAX_CENTRES = 8
# Rays over the pads (where the jaws should touch) and over the fingers behind them, in the tool
# frame: x across the finger's width, z along the approach (the tool centre point is mid-pad).
_PAD_GRID = [(x, z) for x in (-0.008, 0.0, 0.008) for z in (-0.009, 0.0, 0.009)]
_FINGER_GRID = [(x, z) for x in (-0.009, 0.0, 0.009) for z in (-0.016, -0.026, -0.036, -0.043)]


@dataclass(frozen=True, kw_only=True)
class GraspCandidate:
    grasp: Pose  # tool centre point, z along the approach, y along the closing axis
    width_m: float  # between the pads when they touch the object
    preshape_m: float  # jaw opening for the approach
    clearance_m: float  # smallest distance from the gripper to the giver
    score: float


class _Gripper:
    """The gripper's collision boxes, placed at any tool pose and opening without the arm."""

    def __init__(self, world: SimWorld) -> None:
        m, d = world.model, world.data
        self.world = world
        self.scratch = mujoco.MjData(m)
        self.scratch.qpos[:], self.scratch.mocap_pos[:], self.scratch.mocap_quat[:] = d.qpos, d.mocap_pos, d.mocap_quat
        for j in range(m.njnt):  # fully open, so finger offsets are measured from the open stops
            if m.joint(j).name.startswith("ee/") and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
                self.scratch.qpos[m.jnt_qposadr[j]] = 0.0
        mujoco.mj_forward(m, self.scratch)
        s = self.scratch
        T_tcp = _matrix(s.site_xpos[world.tcp_site], s.site_xmat[world.tcp_site])
        self.geoms = [g for g in world.robot_geoms if m.body(m.geom_bodyid[g]).name.startswith("ee/")
                      and (m.geom_contype[g] or m.geom_conaffinity[g])]
        self.offsets = {g: np.linalg.inv(T_tcp) @ _matrix(s.geom_xpos[g], s.geom_xmat[g]) for g in self.geoms}
        self.side = {g: (1.0 if "left" in m.geom(g).name else -1.0 if "right" in m.geom(g).name else 0.0)
                     for g in self.geoms}
        self.palm = [g for g in self.geoms if self.side[g] == 0.0]
        self.open_m = world.scene.effector.max_aperture_m
        self.human = [g for g in world.human_geoms if m.geom_contype[g] or m.geom_conaffinity[g]]
        phalanx = ("proximal", "middle", "distal")
        self.fingers = [g for g in self.human if any(p in m.geom(g).name for p in phalanx)]
        self.rigid = [g for g in self.human if g not in self.fingers]

    def place(self, T_world_tcp: NDArray, aperture_m: float) -> None:
        shift = 0.5 * (self.open_m - min(aperture_m, self.open_m))
        for g in self.geoms:
            T = self.offsets[g].copy()
            T[1, 3] -= self.side[g] * shift  # each finger slides toward the centre line
            W = T_world_tcp @ T
            self.scratch.geom_xpos[g], self.scratch.geom_xmat[g] = W[:3, 3], W[:3, :3].reshape(-1)

    def distance(self, geoms_a, geoms_b, cap_m: float = 0.05) -> float:
        m, s = self.world.model, self.scratch
        return min((mujoco.mj_geomDistance(m, s, a, b, cap_m, None) for a in geoms_a for b in geoms_b), default=cap_m)


def _matrix(pos, xmat) -> NDArray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.asarray(xmat).reshape(3, 3), pos
    return T


class _ObjectRays:
    """Rays against the object's primitives at their current poses."""

    def __init__(self, world: SimWorld) -> None:
        m, d = world.model, world.data
        self.m, self.d = m, d
        self.geoms = [(g, d.geom_xpos[g].copy(), d.geom_xmat[g].copy(), m.geom_size[g].copy(), int(m.geom_type[g]),
                       float(m.geom_rbound[g])) for g in sorted(world.object_geoms)]

    def cast(self, pnt: NDArray, vec: NDArray) -> tuple[float, NDArray] | None:
        """Distance to the first hit along the unit vector vec, and the surface normal there."""
        best, normal = np.inf, np.zeros(3)
        n = np.zeros(3)
        for g, pos, mat, size, gtype, rbound in self.geoms:
            rel = pos - pnt
            along = rel @ vec
            if along < -rbound or np.linalg.norm(rel - along * vec) > rbound:
                continue
            # mju_rayGeom knows primitives only (a mesh aborts the process): meshes go through mj_rayMesh.
            if gtype == mujoco.mjtGeom.mjGEOM_MESH:
                t = mujoco.mj_rayMesh(self.m, self.d, g, pnt, vec, n)
            else:
                t = mujoco.mju_rayGeom(pos, mat, size, pnt, vec, gtype, n)
            if 0 <= t < best:
                best, normal = t, n.copy()
        return None if not np.isfinite(best) else (best, normal)


def _protrusions(rays: _ObjectRays, p, x, y, z, grid, sign: float):
    """How far the object reaches toward the +sign*y jaw at each grid point, and the normals."""
    out = []
    for a, b in grid:
        q = p + a * x + b * z
        hit = rays.cast(q + sign * RAY_START_M * y, -sign * y)
        if hit is not None:
            out.append((RAY_START_M - hit[0], hit[1]))
    return out


def _evaluate(world: SimWorld, rays: _ObjectRays, grip: _Gripper, p: NDArray, y: NDArray, z: NDArray,
              com: NDArray) -> GraspCandidate | None:
    x = np.cross(y, z)
    sides = []
    for sign in (1.0, -1.0):
        pad = _protrusions(rays, p, x, y, z, _PAD_GRID, sign)
        if not pad:
            return None  # the jaw would close on nothing
        reach, normal = max(pad, key=lambda r: r[0])
        behind = _protrusions(rays, p, x, y, z, _FINGER_GRID, sign)
        sides.append((reach, normal, max([r for r, _ in behind], default=-np.inf)))
    (rp, np_, fp), (rm, nm, fm) = sides
    angle = max(np.arccos(np.clip(np_ @ y, -1, 1)), np.arccos(np.clip(-(nm @ y), -1, 1)))
    if angle > MAX_CONTACT_ANGLE_RAD:
        return None
    # Centre the jaws on the object: coupled fingers touch both sides at once, pushing nothing.
    p = p + y * (rp - rm) / 2
    width = rp + rm
    reach = max(width / 2, fp - (rp - rm) / 2, fm + (rp - rm) / 2)
    half_open = reach + max(MIN_PAD_CLEARANCE_M, min(PAD_CLEARANCE_M, grip.open_m / 2 - reach))
    preshape = 2 * half_open
    if width <= 0.004 or preshape > grip.open_m:
        return None
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.column_stack([x, y, z]), p
    grip.place(T, width)
    obj = sorted(world.object_geoms)
    if grip.distance(grip.palm, obj) < PALM_CLEARANCE_M:
        return None
    clear, rigid = grip.distance(grip.geoms, grip.fingers), grip.distance(grip.geoms, grip.rigid)
    for back in (0.0, *APPROACH_CHECKS_M):
        Tb = T.copy()
        Tb[:3, 3] = p - back * z
        grip.place(Tb, preshape)
        clear = min(clear, grip.distance(grip.geoms, grip.fingers))
        rigid = min(rigid, grip.distance(grip.geoms, grip.rigid))
        if grip.distance(grip.geoms, obj) < OBJECT_CLEARANCE_M:
            return None  # the open jaws would knock the object on the way in
        if clear < FINGER_TOUCH_M or rigid < HUMAN_CLEARANCE_M:
            return None
    # The squeeze line should pass near the centre of mass (no turning under gravity) with the
    # normals along it (no squeezing out); clearance beyond a couple of centimetres earns nothing.
    off = com - p
    lever = float(np.linalg.norm(off - (off @ y) * y))
    score = min(clear, 0.02) + 2.0 * min(clear, 0.0) - lever - 0.1 * angle
    grasp = Pose(position_m=tuple(p), quat_wxyz=tuple(matrix_to_quat(T[:3, :3])))
    return GraspCandidate(grasp=grasp, width_m=float(width), preshape_m=float(preshape), clearance_m=float(clear),
                          score=float(score))


def _unit(v: NDArray) -> NDArray:
    return v / np.linalg.norm(v)


def approach_directions(world: SimWorld, center: NDArray) -> list[NDArray]:
    """From the robot's side of the object: straight at the palm, from above, and in between."""
    if cast(GiverConfig, world.scene.config.giver).hold is HoldType.OPEN_PALM:  # a human-to-robot scene
        return [np.array([0.0, 0.0, -1.0])]
    z0 = _unit(np.array(world.ground_truth().palm_pose.position_m) - center)
    down = np.array([0.0, 0.0, -1.0])
    side = np.cross(z0, down)
    side = _unit(side) if np.linalg.norm(side) > 1e-6 else np.array([0.0, 1.0, 0.0])
    dirs = [_unit(np.cos(t) * z0 + np.sin(t) * down) for t in np.radians([0, 30, 60, 90])]
    dirs += [_unit(np.cos(t) * z0 + s * np.sin(t) * side) for t in np.radians([40]) for s in (1, -1)]
    dirs.append(_unit(np.cos(np.radians(25)) * z0 - np.sin(np.radians(25)) * down))  # a little from below
    return dirs


def _centres(world: SimWorld, z0: NDArray) -> list[NDArray]:
    """Where the squeeze line may pass: the centre of mass, main parts' centres and points along long
    parts; of many-part objects (a cup's wall slabs, a chain's links) those nearest the robot."""
    m, d = world.model, world.data
    com = d.xipos[world.object_body].copy()
    out = []
    for g in sorted(world.object_geoms):
        half = _half_extents(m, g)
        if np.prod(half) < 0.2 * max(np.prod(_half_extents(m, h)) for h in world.object_geoms):
            continue  # studs, caps and clips are no place for the jaws
        c, R = d.geom_xpos[g].copy(), d.geom_xmat[g].reshape(3, 3)
        out.append(c)
        axis = int(np.argmax(half))
        if half[axis] > 0.03:
            out += [c + R[:, axis] * f * half[axis] for f in (-0.6, -0.3, 0.3, 0.6)]
    out.sort(key=lambda c: float((c - com) @ z0))
    return [com] + out[:MAX_CENTRES - 1]


def _half_extents(m: mujoco.MjModel, g: int) -> NDArray:
    size, t = m.geom_size[g], m.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return np.full(3, size[0])
    if t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return np.array([size[0], size[0], size[1] + size[0]])
    if t == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return np.array([size[0], size[0], size[1]])
    return np.array(size[:3])


def _closing_axes(world: SimWorld, z: NDArray, u: NDArray, v: NDArray) -> list[NDArray]:
    """The main parts' own axes across the approach (flat faces squeeze square), then a fan of others."""
    d = world.data
    axes: list[NDArray] = []
    for g in sorted(world.object_geoms):
        for a in d.geom_xmat[g].reshape(3, 3).T:
            a = a - (a @ z) * z
            if np.linalg.norm(a) > 0.5 and all(abs(a @ b) < 0.99 * np.linalg.norm(a) for b in axes):
                axes.append(_unit(a))
    axes = axes[:6]
    fan = [np.cos(th) * u + np.sin(th) * v for th in np.arange(6) * np.pi / 6]
    return axes + [f for f in fan if all(abs(f @ b) < 0.97 for b in axes)]


REACH_CHECKS = 16  # tool poses along the reach from home to the pre-grasp, each checked for the object
REACH_CLEARANCE_M = 0.005


def reach_is_clear(world: SimWorld, start: Pose, pregrasp: Pose, aperture_m: float) -> bool:
    """Whether the open gripper on the straight tool line from `start` to `pregrasp` (the spine's
    reach) keeps clear of the object: a long object held out toward the robot lies across the way
    to a grasp from the side. (The giver's hand is checked at the grasp and along the approach.)"""
    grip, line = _Gripper(world), PoseLine(start, pregrasp)
    obj = sorted(world.object_geoms)
    for k in range(1, REACH_CHECKS + 1):
        grip.place(line.at(k / REACH_CHECKS).matrix, aperture_m)
        if grip.distance(grip.geoms, obj) < REACH_CLEARANCE_M:
            return False
    return True


def grasp_candidates(world: SimWorld) -> list[GraspCandidate]:
    """Every checked grasp, best first; empty when no side of the object fits the jaws clear of the giver."""
    rays, grip = _ObjectRays(world), _Gripper(world)
    com = world.data.xipos[world.object_body].copy()
    ref_y = world.tcp_pose().rotation[:, 1]
    found: list[GraspCandidate] = []
    dirs = approach_directions(world, com)
    centres = _centres(world, dirs[0])
    for z in dirs:
        u = _unit(np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0]))
        v = np.cross(z, u)
        for c in centres:
            front = rays.cast(c - 0.3 * z, z)
            if front is None:
                continue
            s_front = front[0] - 0.3  # the object's front along z, relative to c
            depths = {float(np.clip(0.0, s_front + MIN_PAD_DEPTH_M, s_front + MAX_PAD_DEPTH_M)),
                      s_front + MIN_PAD_DEPTH_M, s_front + 0.022}
            for y in _closing_axes(world, z, u, v):
                y = y if y @ ref_y >= 0 else -y  # the jaws are symmetric: keep the wrist turn small
                for s in depths:
                    cand = _evaluate(world, rays, grip, c + s * z, y, z, com)
                    if cand is not None:
                        found.append(cand)
    return sorted(found, key=lambda cand: -cand.score)
