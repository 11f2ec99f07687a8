"""Per-pixel parallel-jaw grasp labels from the simulator's geometry, for the HANet data set.

A label answers, for one object pixel and one in-plane jaw orientation theta: would the robot's
parallel-jaw gripper (8 cm stroke, `sim/effectors/parallel_jaw.py`), approaching along the
camera ray through that pixel with its jaws across the image direction theta, close on the
object and keep every jaw and finger more than 1 cm from the giver's hand?

The geometry is evaluated analytically and vectorised over all candidates of an image, without
ray casts or collision queries (a MuJoCo distance query per gripper box, hand geom and candidate
would cost seconds an image on this machine):

- the object is a cloud of surface points with their normals, sampled on its geoms' exact
  shapes (`surface_points`); the gripper is its five collision boxes (palm, two fingers, two
  pads) placed at the tool centre point (TCP, mid-pad, z along the approach, y across the jaws);
- the TCP sits behind the visible surface point by half the object's thickness along the ray
  (at least 3 mm, at most 15 mm, so that the pads reach over the front); the jaws centre
  themselves on what lies between them, as the self-centring gripper does;
- good if: what lies between the fingers (finger width, from the fingers' tips to 3 mm short of
  the gripper's palm) spans 4 mm to the stroke less 2 x 3 mm; the pads touch it; the contact
  normals at the two extremes lie within 30 degrees of the closing axis (else it squeezes out);
  nothing of the object reaches the gripper's palm; and the five boxes, closed on the object,
  open (object width + 2 x 8 mm) and open 4 cm back along the approach (the seed's pre-grasp),
  keep `hand_clearance_m` from every giver geom, `obstacle_clearance_m` from other objects and
  stay above the table top.
- obstacles are approximated by chains or grids of inscribed spheres (`geom_spheres`), so
  distances to boxes are exact per sphere and slightly long between spheres (<= 1-2 mm for the
  hand's capsules and boxes).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.sim.effectors.parallel_jaw import FINGER_HALF_M, PAD_HALF_M, PALM_HALF_M, STROKE_M

THETAS_DEG = (0.0, 45.0, 90.0, -45.0)
APERTURE_M = 2 * STROKE_M  # 8 cm between the pads when open
PAD_CLEARANCE_M = 0.008  # each open jaw clears the object by this much on the way in
MIN_WIDTH_M = 0.004
SIDE_CLEARANCE_M = 0.003  # the jaws never close on something wider than the stroke less this per side
MAX_CONTACT_ANGLE_DEG = 30.0
PRE_GRASP_BACK_M = 0.04  # the seed's pre-grasp, 4 cm back along the approach
_FINGER_TIP_Z = PAD_HALF_M[2]  # the TCP is mid-pad; the tips lie this far ahead of it
_PALM_FACE_Z = _FINGER_TIP_Z - 2 * FINGER_HALF_M[2]  # the gripper palm's face, behind the TCP
_G = mujoco.mjtGeom


@dataclass(frozen=True, kw_only=True)
class ObjectCloud:
    """Surface points of the object to grasp, in the world (metres), with outward unit normals."""

    points_m: NDArray[np.float32]  # M x 3
    normals: NDArray[np.float32]  # M x 3


@dataclass(frozen=True, kw_only=True)
class Obstacles:
    """What the gripper must keep clear of: spheres (world centres, radii, required clearance, all
    metres) and a table top (world z), None where there is no table under the scene."""

    centres_m: NDArray[np.float32]  # K x 3
    radii_m: NDArray[np.float32]  # K
    clearance_m: NDArray[np.float32]  # K
    table_top_m: float | None = None
    table_xy_m: tuple[float, float, float, float] = (-np.inf, np.inf, -np.inf, np.inf)  # x0, x1, y0, y1
    shallow_grasps: bool = False  # also try the TCP just above a thin object's far side (objects on a table)


def _geom_pose(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> tuple[NDArray, NDArray]:
    return data.geom_xpos[g].copy(), data.geom_xmat[g].reshape(3, 3).copy()


def _box_half(model: mujoco.MjModel, g: int) -> NDArray:
    t, s = int(model.geom_type[g]), model.geom_size[g]
    if t == _G.mjGEOM_BOX or t == _G.mjGEOM_ELLIPSOID:
        return np.array(s[:3], float)
    if t == _G.mjGEOM_MESH:  # the bounding box in the geom frame
        return np.array(model.geom_aabb[g][3:], float)
    return np.array([s[0], s[0], s[1] + (s[0] if t == _G.mjGEOM_CAPSULE else 0.0)])


def geom_spheres(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> tuple[NDArray, NDArray]:
    """Spheres inscribed in geom g (world centres K x 3, radii K): a chain along capsules and
    long cylinders, a grid across boxes, ellipsoids, flat cylinders and (bounding boxes of) meshes."""
    pos, R = _geom_pose(model, data, g)
    t, s = int(model.geom_type[g]), model.geom_size[g]
    if t == _G.mjGEOM_SPHERE:
        return pos[None], np.array([s[0]])
    if t in (_G.mjGEOM_CAPSULE, _G.mjGEOM_CYLINDER) and (t == _G.mjGEOM_CAPSULE or s[1] >= s[0]):
        r = float(s[0])
        half_len = float(s[1]) if t == _G.mjGEOM_CAPSULE else float(s[1]) - r
        n = max(2, int(np.ceil(2 * half_len / (0.5 * r))) + 1)
        chain = np.zeros((n, 3))
        chain[:, 2] = np.linspace(-half_len, half_len, n)
        return pos + chain @ R.T, np.full(n, r)
    if t == _G.mjGEOM_MESH:
        pos = pos + R @ np.array(model.geom_aabb[g][:3])
    half = _box_half(model, g)
    r = float(half.min())
    step = max(r, 0.004)
    axes = [np.linspace(-(h - r), h - r, max(1, int(np.ceil(2 * (h - r) / step)) + 1)) for h in half]
    local = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    if t == _G.mjGEOM_ELLIPSOID or (t == _G.mjGEOM_CYLINDER):
        keep = (local[:, :2] ** 2 / np.maximum(half[:2] - r, 1e-6) ** 2).sum(1) <= 1.0 + 1e-9
        local = local[keep] if keep.any() else np.zeros((1, 3))
    return pos + local @ R.T, np.full(len(local), r)


def _unit_sphere(n: int) -> NDArray:
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    th = np.pi * (1 + 5 ** 0.5) * k
    return np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)


def _geom_surface(model: mujoco.MjModel, g: int, spacing: float) -> tuple[NDArray, NDArray]:
    """Surface points and outward normals of geom g in its own frame."""
    t, s = int(model.geom_type[g]), model.geom_size[g]
    if t == _G.mjGEOM_MESH:
        mid = int(model.geom_dataid[g])
        adr, num = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        v = np.array(model.mesh_vert[adr:adr + num], float)
        c = v.mean(0)  # convex pieces: normals point away from the centre
        nrm = v - c
        return v, nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-9)
    if t in (_G.mjGEOM_SPHERE, _G.mjGEOM_ELLIPSOID):
        radii = np.full(3, s[0]) if t == _G.mjGEOM_SPHERE else np.array(s[:3])
        area = 4 * np.pi * np.mean([radii[0] * radii[1], radii[1] * radii[2], radii[0] * radii[2]])
        u = _unit_sphere(max(12, int(area / spacing ** 2)))
        nrm = u / radii
        return u * radii, nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    if t in (_G.mjGEOM_CAPSULE, _G.mjGEOM_CYLINDER):
        r, h = float(s[0]), float(s[1])
        na, nz = max(8, int(2 * np.pi * r / spacing)), max(2, int(2 * h / spacing) + 1)
        a, z = np.meshgrid(np.linspace(0, 2 * np.pi, na, endpoint=False), np.linspace(-h, h, nz))
        nrm = np.stack([np.cos(a), np.sin(a), 0 * a], -1).reshape(-1, 3)
        pts = nrm * r + np.stack([0 * a, 0 * a, z], -1).reshape(-1, 3)
        if t == _G.mjGEOM_CAPSULE:
            u = _unit_sphere(max(12, int(4 * np.pi * r * r / spacing ** 2)))
            caps = u * r + np.where(u[:, 2:] >= 0, h, -h) * np.array([0, 0, 1.0])
            return np.vstack([pts, caps]), np.vstack([nrm, u])
        rr, aa = np.meshgrid(np.linspace(0, r, max(2, int(r / spacing) + 1)), np.linspace(0, 2 * np.pi, na, endpoint=False))
        disc = np.stack([rr * np.cos(aa), rr * np.sin(aa), 0 * rr], -1).reshape(-1, 3)
        caps = np.vstack([disc + [0, 0, h], disc - [0, 0, h]])
        cap_n = np.vstack([np.tile([0, 0, 1.0], (len(disc), 1)), np.tile([0, 0, -1.0], (len(disc), 1))])
        return np.vstack([pts, caps]), np.vstack([nrm, cap_n])
    half = _box_half(model, g)
    pts, nrms = [], []
    for ax in range(3):
        o1, o2 = [k for k in range(3) if k != ax]
        u, v = np.meshgrid(np.linspace(-half[o1], half[o1], max(2, int(2 * half[o1] / spacing) + 1)),
                           np.linspace(-half[o2], half[o2], max(2, int(2 * half[o2] / spacing) + 1)))
        for sign in (1.0, -1.0):
            p = np.zeros((u.size, 3))
            p[:, o1], p[:, o2], p[:, ax] = u.ravel(), v.ravel(), sign * half[ax]
            face_n = np.zeros_like(p)
            face_n[:, ax] = sign
            pts.append(p)
            nrms.append(face_n)
    return np.vstack(pts), np.vstack(nrms)


def surface_points(model: mujoco.MjModel, data: mujoco.MjData, geoms, max_points: int = 3000) -> ObjectCloud:
    """The geoms' surfaces as about `max_points` points (spacing 3 mm or coarser) in the world."""
    def sample(spacing: float) -> tuple[NDArray, NDArray]:
        ps, ns = [], []
        for g in sorted(geoms):
            p, n = _geom_surface(model, g, spacing)
            pos, R = _geom_pose(model, data, g)
            ps.append(p @ R.T + pos)
            ns.append(n @ R.T)
        return np.vstack(ps), np.vstack(ns)

    p, n = sample(0.003)
    if len(p) > max_points:
        p, n = sample(0.003 * np.sqrt(len(p) / max_points))
    return ObjectCloud(points_m=p.astype(np.float32), normals=n.astype(np.float32))


def obstacles_from(model: mujoco.MjModel, data: mujoco.MjData, groups: list[tuple[list[int], float]], *,
                   table_geom: int | None = None, shallow_grasps: bool = False) -> Obstacles:
    """Obstacles from (geoms, clearance) groups and the table geom (its top face and extent)."""
    cs, rs, cl = [np.zeros((0, 3))], [np.zeros(0)], [np.zeros(0)]
    for geoms, clearance in groups:
        for g in geoms:
            c, r = geom_spheres(model, data, g)
            cs.append(c)
            rs.append(r)
            cl.append(np.full(len(r), clearance))
    top, xy = None, (-np.inf, np.inf, -np.inf, np.inf)
    if table_geom is not None:
        p, h = data.geom_xpos[table_geom], model.geom_size[table_geom]
        top, xy = float(p[2] + h[2]), (float(p[0] - h[0]), float(p[0] + h[0]), float(p[1] - h[1]), float(p[1] + h[1]))
    return Obstacles(centres_m=np.vstack(cs).astype(np.float32), radii_m=np.concatenate(rs).astype(np.float32),
                     clearance_m=np.concatenate(cl).astype(np.float32), table_top_m=top, table_xy_m=xy,
                     shallow_grasps=shallow_grasps)


def closing_axes(rays: NDArray, R_world_camera: NDArray, theta_deg: float) -> NDArray:
    """World closing axes (N x 3) for image direction theta (0: image +x, 90: image up), made
    perpendicular to each approach ray (N x 3 unit, world)."""
    th = np.radians(theta_deg)
    a = R_world_camera @ np.array([np.cos(th), -np.sin(th), 0.0])  # the optical frame's y points down
    y = a[None] - (rays @ a)[:, None] * rays
    return y / np.maximum(np.linalg.norm(y, axis=1, keepdims=True), 1e-9)


def _gripper_boxes(opening: NDArray) -> list[tuple[NDArray, NDArray]]:
    """(centre C x 3 in the TCP frame, half sizes 3) of the palm, fingers and pads at these openings."""
    z = np.zeros_like(opening)
    pad_y = opening / 2 + PAD_HALF_M[1]
    fin_y = opening / 2 + 2 * PAD_HALF_M[1] + FINGER_HALF_M[1]
    fin_z = _PALM_FACE_Z + FINGER_HALF_M[2]
    out = [(np.stack([z, z, z + _PALM_FACE_Z - PALM_HALF_M[2]], 1), np.array(PALM_HALF_M))]
    for sign in (1.0, -1.0):
        out.append((np.stack([z, sign * fin_y, z + fin_z], 1), np.array(FINGER_HALF_M)))
        out.append((np.stack([z, sign * pad_y, z], 1), np.array(PAD_HALF_M)))
    return out


def _clear(obst: Obstacles, tcp: NDArray, frames: NDArray, opening: NDArray) -> NDArray[np.bool_]:
    """Whether the gripper at each TCP (C x 3), frame (C x 3 x 3, columns x y z) and opening keeps
    its clearances."""
    ok = np.ones(len(tcp), bool)
    boxes = _gripper_boxes(opening)
    if len(obst.centres_m):
        local = np.einsum("cki,cij->ckj", obst.centres_m[None] - tcp[:, None], frames)
        need = obst.radii_m + obst.clearance_m
        for centre, half in boxes:
            d = np.linalg.norm(np.maximum(np.abs(local - centre[:, None]) - half, 0.0), axis=2)
            ok &= (d >= need).all(axis=1)
    if obst.table_top_m is not None:
        x0, x1, y0, y1 = obst.table_xy_m
        for centre, half in boxes:
            cw = tcp + np.einsum("cij,cj->ci", frames, centre)
            low = cw[:, 2] - np.abs(frames[:, 2, :]) @ half
            over = (cw[:, 0] > x0) & (cw[:, 0] < x1) & (cw[:, 1] > y0) & (cw[:, 1] < y1)
            ok &= ~over | (low >= obst.table_top_m + SIDE_CLEARANCE_M)
    return ok


def grasp_labels(points_m: NDArray, rays: NDArray, R_world_camera: NDArray, cloud: ObjectCloud,
                 obstacles: Obstacles, *, chunk: int = 96) -> NDArray[np.bool_]:
    """Good (True) or bad per candidate and theta (N x 4, THETAS_DEG order): surface points on the
    object (N x 3, world), approach along `rays` (N x 3 unit, world)."""
    n = len(points_m)
    out = np.zeros((n, len(THETAS_DEG)), bool)
    if n == 0:
        return out
    obj, Nrm = cloud.points_m.astype(np.float32), cloud.normals.astype(np.float32)
    points_m, rays = np.asarray(points_m, np.float64), np.asarray(rays, np.float64)
    cos_max = np.cos(np.radians(MAX_CONTACT_ANGLE_DEG))
    for k, theta in enumerate(THETAS_DEG):
        Y = closing_axes(rays, R_world_camera, theta)
        X = np.cross(Y, rays)
        for a in range(0, n, chunk):
            sl = slice(a, min(n, a + chunk))
            F = np.stack([X[sl], Y[sl], rays[sl]], axis=2)  # C x 3 x 3, columns x y z
            F32 = F.astype(np.float32)
            q = np.matmul(obj, F32) - np.matmul(points_m[sl, None].astype(np.float32), F32)  # object in each candidate frame
            qx, qy, qz = q[..., 0], q[..., 1], q[..., 2]
            column = (np.abs(qx) <= 0.004) & (np.abs(qy) <= 0.004)
            thick = np.where(column, qz, 0.0).max(axis=1)
            depths = [np.clip(thick / 2, 0.003, 0.015)]
            if obstacles.shallow_grasps:  # flat objects on a table: pad tips 13 mm short of the far side
                depths.append(np.clip(thick - 0.013, -0.008, 0.015))
            for s in depths:
                zt = qz - s[:, None]
                slab = np.abs(qx) <= FINGER_HALF_M[0]
                jaw = slab & (zt >= _PALM_FACE_Z + SIDE_CLEARANCE_M) & (zt <= _FINGER_TIP_Z)
                pads = (slab & (np.abs(zt) <= PAD_HALF_M[2])).sum(axis=1) >= 2
                hi = np.where(jaw, qy, -np.inf)
                lo = np.where(jaw, qy, np.inf)
                y_hi, y_lo = hi.max(axis=1), lo.min(axis=1)
                width = y_hi - y_lo
                yc = np.where(np.isfinite(width), (y_hi + y_lo) / 2, 0.0)
                fits = pads & np.isfinite(width) & (width >= MIN_WIDTH_M) & (width <= APERTURE_M - 2 * SIDE_CLEARANCE_M)
                # Each jaw meets a surface facing it: some point within 2 mm of the extreme has its
                # normal within the contact angle of the closing axis (edges of a face count once).
                ny = Y[sl].astype(np.float32) @ Nrm.T
                n_hi = np.where(jaw & (qy >= y_hi[:, None] - 0.002), ny, -1.0).max(axis=1)
                n_lo = np.where(jaw & (qy <= y_lo[:, None] + 0.002), -ny, -1.0).max(axis=1)
                fits &= (n_hi >= cos_max) & (n_lo >= cos_max)
                palm = (zt < _PALM_FACE_Z + SIDE_CLEARANCE_M) & (np.abs(qx) <= PALM_HALF_M[0] + SIDE_CLEARANCE_M) & \
                       (np.abs(qy - yc[:, None]) <= PALM_HALF_M[1] + SIDE_CLEARANCE_M)
                fits &= ~palm.any(axis=1)
                idx = np.flatnonzero(fits)
                if len(idx):
                    w = np.where(np.isfinite(width[idx]), width[idx], 0.0)
                    tcp = points_m[sl][idx] + s[idx, None] * rays[sl][idx] + yc[idx, None] * Y[sl][idx]
                    frames = F[idx]
                    pre = np.minimum(w + 2 * PAD_CLEARANCE_M, APERTURE_M)
                    ok = _clear(obstacles, tcp, frames, w) & _clear(obstacles, tcp, frames, pre)
                    ok &= _clear(obstacles, tcp - PRE_GRASP_BACK_M * rays[sl][idx], frames, pre)
                    out[a + idx[ok], k] = True
    return out


__all__ = ["APERTURE_M", "THETAS_DEG", "ObjectCloud", "Obstacles", "closing_axes", "geom_spheres", "grasp_labels",
           "obstacles_from", "surface_points"]
