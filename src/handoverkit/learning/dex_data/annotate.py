"""Approach-based grasp annotation of one object (seed 002, Sec. VI-B, after Eppner et al.).

512 surface points (farthest-point sampled from an area-weighted sample of the parts' surfaces, the
points inside another part dropped); at each point the hand approaches against the outward normal:
its tcp z axis is -normal, the tcp sits `depth` past the point along the approach, and the fingers
(tcp x) turn about the approach by each in-plane rotation. Every (point, depth, rotation, taxonomy)
is closed and hold-tested (`hold_test.GraspWorld`). Depths and rotations: the seed gives no numbers;
ours are DEPTHS_M (the palm 3 cm to 0 cm from the point) and ROTATIONS (4, 90 deg apart).

Frames: everything in the object frame; the recorded hand pose is the hand base's ("base" of
`sim/effectors/dexterous.py`), position and quaternion (w, x, y, z).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import matrix_to_quat, quat_to_matrix
from handoverkit.learning.dex_data.hold_test import GraspWorld, tcp_to_base
from handoverkit.learning.dex_data.taxonomy import TAXONOMIES, Taxonomy
from handoverkit.sim.objects import ObjectModel, ObjectPart

POINTS = 512
DEPTHS_M = (0.0, 0.01, 0.02, 0.03)  # tcp past the surface point; the tcp is 3 cm in front of the palm
ROTATIONS = 4  # in-plane rotations about the approach axis, evenly spaced over 360 deg
RECORD_FIELDS = ("object_id", "point_index", "taxonomy", "depth_m", "rotation_rad", "hand_pos_m", "hand_quat_wxyz",
                 "joints_rad", "success", "penetration_m")


def _part_mesh(p: ObjectPart):
    import trimesh

    if p.mesh is not None:
        mesh = trimesh.Trimesh(p.mesh.vertices, p.mesh.faces, process=False)
    elif p.geom_type == "box":
        mesh = trimesh.creation.box(extents=2 * np.array(p.size_m))
    elif p.geom_type in ("sphere", "ellipsoid"):
        mesh = trimesh.creation.icosphere(subdivisions=3)
        mesh.apply_scale(np.array(p.size_m if p.geom_type == "ellipsoid" else p.size_m * 3))
    elif p.geom_type == "cylinder":
        mesh = trimesh.creation.cylinder(radius=p.size_m[0], height=2 * p.size_m[1], sections=32)
    else:
        mesh = trimesh.creation.capsule(radius=p.size_m[0], height=2 * p.size_m[1], count=[16, 16])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quat_to_matrix(np.array(p.quat_wxyz)), p.pos_m
    mesh.apply_transform(T)
    return mesh


def _inside(mesh, pts: NDArray[np.float64], margin: float = 1e-4) -> NDArray[np.bool_]:
    """Inside a convex mesh: behind every face plane."""
    n = mesh.face_normals
    d = np.einsum("ij,ij->i", n, mesh.vertices[mesh.faces[:, 0]])
    return np.all(pts @ n.T - d < -margin, axis=1)


def surface_points(obj: ObjectModel, n: int = POINTS, seed: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """n points (object frame, m) on the outer surface of the object and their outward unit normals."""
    import trimesh

    rng = np.random.default_rng(seed)
    meshes = [_part_mesh(p) for p in obj.parts if p.collides]
    areas = np.array([m.area for m in meshes])
    pts, nrm = [], []
    for k, (mesh, count) in enumerate(zip(meshes, rng.multinomial(8 * n, areas / areas.sum()))):
        if count == 0:
            continue
        p, face = trimesh.sample.sample_surface(mesh, int(count), seed=int(rng.integers(1 << 31)))
        keep = np.ones(len(p), bool)
        for j, other in enumerate(meshes):
            if j != k:
                keep &= ~_inside(other, p)
        pts.append(p[keep])
        nrm.append(mesh.face_normals[face[keep]])
    P, N = np.vstack(pts), np.vstack(nrm)
    chosen = [int(rng.integers(len(P)))]  # farthest-point sampling: an even cover of the surface
    dist = np.linalg.norm(P - P[chosen[0]], axis=1)
    for _ in range(min(n, len(P)) - 1):
        chosen.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(P - P[chosen[-1]], axis=1))
    return P[chosen], N[chosen]


def approach_tcp(point: NDArray[np.float64], normal: NDArray[np.float64], depth_m: float,
                 rotation_rad: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The tcp pose approaching `point` against `normal`: position and rotation (columns x, y, z)."""
    z = -normal / np.linalg.norm(normal)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x0 = np.cross(z, helper)
    x0 /= np.linalg.norm(x0)
    y0 = np.cross(z, x0)
    x = np.cos(rotation_rad) * x0 + np.sin(rotation_rad) * y0
    return point - depth_m * normal, np.stack([x, np.cross(z, x), z], axis=1)


@dataclass(frozen=True, kw_only=True)
class AnnotationConfig:
    points: int = POINTS
    depths_m: tuple[float, ...] = DEPTHS_M
    rotations: int = ROTATIONS
    taxonomies: tuple[str, ...] = tuple(t.name for t in TAXONOMIES)
    hold_s: float = 2.0  # per push direction (DexGraspBench)
    seed: int = 0


def annotate_object(obj: ObjectModel, object_id: int, cfg: AnnotationConfig,
                    point_indices: Sequence[int] | None = None) -> dict[str, NDArray]:
    """Every grasp attempt on `obj` as columns named RECORD_FIELDS, plus the sampled points and normals."""
    pts, nrm = surface_points(obj, cfg.points, cfg.seed)
    world = GraspWorld(obj)
    taxes: list[Taxonomy] = [t for t in TAXONOMIES if t.name in cfg.taxonomies]
    rows: dict[str, list] = {f: [] for f in RECORD_FIELDS}
    idx = range(len(pts)) if point_indices is None else point_indices
    for i in idx:
        for depth in cfg.depths_m:
            for r in range(cfg.rotations):
                rot = 2 * np.pi * r / cfg.rotations
                p_tcp, R_tcp = approach_tcp(pts[i], nrm[i], depth, rot)
                p_base, R_base = tcp_to_base(p_tcp, R_tcp)
                for tax in taxes:
                    res = world.try_grasp(p_base, R_base, tax.initial, tax.final, hold_s=cfg.hold_s)
                    for f, v in (("object_id", object_id), ("point_index", i), ("taxonomy", tax.index),
                                 ("depth_m", depth), ("rotation_rad", rot), ("hand_pos_m", p_base),
                                 ("hand_quat_wxyz", matrix_to_quat(R_base)), ("joints_rad", res.q_final_rad),
                                 ("success", res.success), ("penetration_m", res.penetration_m)):
                        rows[f].append(v)
    out = {f: np.asarray(v) for f, v in rows.items()}
    out["points_m"], out["normals"] = pts, nrm
    return out


__all__ = ["DEPTHS_M", "POINTS", "RECORD_FIELDS", "ROTATIONS", "AnnotationConfig", "annotate_object",
           "approach_tcp", "surface_points"]
