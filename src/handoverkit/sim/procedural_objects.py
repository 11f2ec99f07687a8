"""Procedural household-like objects for the dexterous grasp data set (seed 002, Sec. VI-A: 200
training objects of many shapes and sizes; 15 novel test objects of everyday shapes).

Every object is a union of convex parts, each a MuJoCo primitive or a closed (watertight) convex mesh,
so contacts are exact and no decomposition is needed: boxes, cylinders, spheres, ellipsoids, tori
(a ring of capsules), bottles (body, frustum shoulder, neck, cap), mugs (a solid body and a capsule
handle), tools (handle and head), superquadrics, random convex hulls and random composites.
Longest sides 3-25 cm. `training_object(i, seed)` is a pure function of (i, seed); `novel_objects()`
are 15 fixed everyday shapes (ball, mug, bottle, banana, box, marker, ...), built by other code paths
than the training kinds, so the two sets never share an object.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import axis_angle_to_quat
from handoverkit.sim.objects import MeshGeometry, ObjectModel, ObjectPart

TRAIN_KINDS = ("box", "cylinder", "sphere", "ellipsoid", "torus", "bottle", "mug", "tool", "superquadric",
               "convex", "composite")
SIDE_RANGE_M = (0.03, 0.25)
DENSITY_RANGE = (300.0, 900.0)  # kg/m^3: foam, wood and plastic household goods
MASS_RANGE_KG = (0.03, 0.8)


def _quat(axis, deg: float) -> tuple[float, float, float, float]:
    return tuple(float(v) for v in axis_angle_to_quat(np.array(axis, float), math.radians(deg)))  # type: ignore[return-value]


_ALONG_X = _quat((0, 1, 0), 90)  # a cylinder or capsule (local z) laid along x


def _hull_part(name: str, points: NDArray[np.float64], pos=(0.0, 0.0, 0.0)) -> ObjectPart:
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    faces = hull.simplices.copy()
    centre = points[hull.vertices].mean(axis=0)
    for k, f in enumerate(faces):  # outward winding: MuJoCo and trimesh read normals from it
        a, b, c = points[f]
        if np.dot(np.cross(b - a, c - a), a - centre) < 0:
            faces[k] = f[::-1]
    used = np.unique(faces)
    remap = np.full(len(points), -1)
    remap[used] = np.arange(len(used))
    return ObjectPart(name=name, geom_type="mesh", pos_m=tuple(float(v) for v in pos),  # type: ignore[arg-type]
                      mesh=MeshGeometry(points[used], remap[faces].astype(np.int32)))


def _frustum(name: str, r0: float, r1: float, h: float, z0: float, n: int = 24) -> ObjectPart:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a)], 1)
    pts = np.vstack([np.column_stack([ring * r0, np.full(n, z0)]), np.column_stack([ring * r1, np.full(n, z0 + h)])])
    return _hull_part(name, pts)


def _superquadric_points(a: NDArray[np.float64], e1: float, e2: float, n: int = 16) -> NDArray[np.float64]:
    def f(w, e):
        return np.sign(np.sin(w)) * np.abs(np.sin(w)) ** e, np.sign(np.cos(w)) * np.abs(np.cos(w)) ** e

    eta, om = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, n), np.linspace(-np.pi, np.pi, 2 * n, endpoint=False))
    se, ce = f(eta, e1)
    so, co = f(om, e2)
    pts = np.stack([a[0] * ce * co, a[1] * ce * so, a[2] * se], -1).reshape(-1, 3)
    return np.unique(np.round(pts, 6), axis=0)


def _ring(prefix: str, major: float, tube: float, n: int, arc_deg: float = 360.0, centre=(0.0, 0.0, 0.0),
          plane: str = "xy") -> list[ObjectPart]:
    """Capsules along a circular arc (a torus for 360 deg, a handle or a banana for less)."""
    parts = []
    angles = np.radians(np.linspace(-arc_deg / 2, arc_deg / 2, n + 1))
    for k in range(n):
        p0 = np.array([major * np.cos(angles[k]), major * np.sin(angles[k]), 0.0])
        p1 = np.array([major * np.cos(angles[k + 1]), major * np.sin(angles[k + 1]), 0.0])
        if plane == "xz":
            p0, p1 = p0[[0, 2, 1]], p1[[0, 2, 1]]
        mid, seg = (p0 + p1) / 2, p1 - p0
        axis = np.cross([0.0, 0.0, 1.0], seg / np.linalg.norm(seg))
        ang = math.degrees(math.acos(np.clip(seg[2] / np.linalg.norm(seg), -1, 1)))
        q = _quat(axis, ang) if np.linalg.norm(axis) > 1e-9 else (1.0, 0.0, 0.0, 0.0)
        parts.append(ObjectPart(name=f"{prefix}{k}", geom_type="capsule", size_m=(tube, float(np.linalg.norm(seg)) / 2),
                                pos_m=tuple(float(v) for v in mid + np.array(centre)), quat_wxyz=q))  # type: ignore[arg-type]
    return parts


# ---- training kinds ---------------------------------------------------------------------------
def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _box(rng):
    d = sorted([_u(rng, 0.03, 0.25), _u(rng, 0.03, 0.10), _u(rng, 0.02, 0.08)], reverse=True)
    return [ObjectPart(name="body", geom_type="box", size_m=tuple(v / 2 for v in d))]


def _cylinder(rng):
    return [ObjectPart(name="body", geom_type="cylinder", size_m=(_u(rng, 0.008, 0.05), _u(rng, 0.015, 0.125)))]


def _sphere(rng):
    return [ObjectPart(name="body", geom_type="sphere", size_m=(_u(rng, 0.015, 0.06),))]


def _ellipsoid(rng):
    return [ObjectPart(name="body", geom_type="ellipsoid",
                       size_m=(_u(rng, 0.02, 0.12), _u(rng, 0.015, 0.05), _u(rng, 0.015, 0.05)))]


def _torus(rng):
    tube = _u(rng, 0.008, 0.02)
    return _ring("seg", _u(rng, tube + 0.015, 0.08), tube, 12)


def _bottle(rng):
    r, h = _u(rng, 0.02, 0.045), _u(rng, 0.06, 0.16)
    rn, hs, hn = _u(rng, 0.008, min(0.018, r * 0.6)), _u(rng, 0.015, 0.04), _u(rng, 0.015, 0.04)
    z0 = -(h + hs + hn) / 2
    return [ObjectPart(name="body", geom_type="cylinder", size_m=(r, h / 2), pos_m=(0.0, 0.0, z0 + h / 2)),
            _frustum("shoulder", r, rn, hs, z0 + h),
            ObjectPart(name="neck", geom_type="cylinder", size_m=(rn, hn / 2), pos_m=(0.0, 0.0, z0 + h + hs + hn / 2))]


def _mug(rng):
    r, h = _u(rng, 0.03, 0.05), _u(rng, 0.06, 0.12)
    tube = _u(rng, 0.005, 0.009)
    handle = _ring("handle", h * 0.3, tube, 5, arc_deg=180, centre=(r, 0.0, 0.0), plane="xz")
    return [ObjectPart(name="body", geom_type="cylinder", size_m=(r, h / 2)), *handle]


def _tool(rng):
    lh, rh = _u(rng, 0.08, 0.15), _u(rng, 0.01, 0.02)
    head = [_u(rng, 0.02, 0.06), _u(rng, 0.02, 0.1), _u(rng, 0.01, 0.03)]
    return [ObjectPart(name="handle", geom_type="capsule", size_m=(rh, lh / 2), quat_wxyz=_ALONG_X),
            ObjectPart(name="head", geom_type="box", size_m=tuple(v / 2 for v in head), pos_m=(lh / 2 + head[0] / 2, 0, 0))]


def _superquadric(rng):
    a = np.array([_u(rng, 0.02, 0.1), _u(rng, 0.015, 0.06), _u(rng, 0.015, 0.06)])
    return [_hull_part("body", _superquadric_points(a, _u(rng, 0.2, 1.0), _u(rng, 0.2, 1.0)))]


def _convex(rng):
    scale = np.array([_u(rng, 0.03, 0.11), _u(rng, 0.015, 0.05), _u(rng, 0.015, 0.05)])
    pts = rng.normal(size=(int(rng.integers(8, 30)), 3))
    pts = pts / np.linalg.norm(pts, axis=1, keepdims=True) * rng.uniform(0.6, 1.0, (len(pts), 1)) * scale
    return [_hull_part("body", pts)]


def _composite(rng):
    parts = []
    for k in range(int(rng.integers(2, 5))):
        pos = tuple(float(v) for v in rng.uniform(-0.03, 0.03, 3))
        q = _quat(rng.normal(size=3), _u(rng, 0, 180))
        kind = ("box", "cylinder", "sphere", "capsule")[int(rng.integers(4))]
        size = {"box": (_u(rng, 0.01, 0.05), _u(rng, 0.01, 0.04), _u(rng, 0.01, 0.03)),
                "cylinder": (_u(rng, 0.01, 0.035), _u(rng, 0.01, 0.05)), "sphere": (_u(rng, 0.015, 0.04),),
                "capsule": (_u(rng, 0.01, 0.025), _u(rng, 0.01, 0.05))}[kind]
        parts.append(ObjectPart(name=f"p{k}", geom_type=kind, size_m=size, pos_m=pos, quat_wxyz=q))
    return parts


_TRAIN = {"box": _box, "cylinder": _cylinder, "sphere": _sphere, "ellipsoid": _ellipsoid, "torus": _torus,
          "bottle": _bottle, "mug": _mug, "tool": _tool, "superquadric": _superquadric, "convex": _convex,
          "composite": _composite}


def _finish(name: str, category: str, source: str, parts: list[ObjectPart], rng: np.random.Generator,
            mass_kg: float | None = None) -> ObjectModel:
    probe = ObjectModel(name=name, category=category, source=source, parts=tuple(parts), mass_kg=1.0, rgba=(1, 1, 1, 1))
    longest = max(probe.size_m)
    if longest > SIDE_RANGE_M[1]:  # keep within 3-25 cm by scaling the whole shape
        return _finish(name, category, source, [_scaled(p, SIDE_RANGE_M[1] / longest) for p in parts], rng, mass_kg)
    if longest < SIDE_RANGE_M[0]:
        return _finish(name, category, source, [_scaled(p, SIDE_RANGE_M[0] / longest) for p in parts], rng, mass_kg)
    if mass_kg is None:  # overlapping parts count twice: an upper bound, clipped anyway
        volume = sum(p.volume_m3 for p in parts)
        mass_kg = float(np.clip(volume * rng.uniform(*DENSITY_RANGE), *MASS_RANGE_KG))
    colour = tuple(float(v) for v in rng.uniform(0.2, 0.9, 3)) + (1.0,)
    return ObjectModel(name=name, category=category, source=source, parts=tuple(parts), mass_kg=mass_kg,
                       rgba=colour)  # type: ignore[arg-type]


def _scaled(p: ObjectPart, s: float) -> ObjectPart:
    mesh = MeshGeometry(p.mesh.vertices * s, p.mesh.faces) if p.mesh is not None else None
    return ObjectPart(name=p.name, geom_type=p.geom_type, size_m=tuple(v * s for v in p.size_m),
                      pos_m=tuple(v * s for v in p.pos_m), quat_wxyz=p.quat_wxyz, mesh=mesh)  # type: ignore[arg-type]


def training_object(index: int, seed: int = 0) -> ObjectModel:
    """Training object `index` (kinds cycle through TRAIN_KINDS; shapes drawn from (seed, index))."""
    if index < 0:
        raise ConfigError(f"a training object's index must be >= 0, got {index}")
    kind = TRAIN_KINDS[index % len(TRAIN_KINDS)]
    rng = np.random.default_rng([seed, index, 2])
    return _finish(f"proc-{seed}-{index:04d}", kind, "procedural training", _TRAIN[kind](rng), rng)


def training_objects(count: int = 200, seed: int = 0) -> list[ObjectModel]:
    return [training_object(i, seed) for i in range(count)]


def novel_objects() -> list[ObjectModel]:
    """The 15 novel test objects: everyday shapes, never drawn by `training_object`."""
    rng = np.random.default_rng(15)
    cyl = "cylinder"
    specs: list[tuple[str, list[ObjectPart], float]] = [
        ("ball", [ObjectPart(name="body", geom_type="sphere", size_m=(0.033,))], 0.06),
        ("apple", [ObjectPart(name="body", geom_type="ellipsoid", size_m=(0.038, 0.038, 0.034))], 0.18),
        ("mug", [ObjectPart(name="body", geom_type=cyl, size_m=(0.04, 0.05)),
                 *_ring("handle", 0.03, 0.007, 5, 180, centre=(0.04, 0, 0), plane="xz")], 0.3),
        ("bottle", [ObjectPart(name="body", geom_type=cyl, size_m=(0.033, 0.07), pos_m=(0, 0, -0.03)),
                    _frustum("shoulder", 0.033, 0.013, 0.03, 0.04),
                    ObjectPart(name="neck", geom_type=cyl, size_m=(0.013, 0.02), pos_m=(0, 0, 0.09))], 0.35),
        ("banana", _ring("seg", 0.09, 0.017, 6, arc_deg=80, centre=(-0.07, 0, 0)), 0.15),
        ("box", [ObjectPart(name="body", geom_type="box", size_m=(0.035, 0.07, 0.1))], 0.25),
        ("marker", [ObjectPart(name="body", geom_type="capsule", size_m=(0.009, 0.06), quat_wxyz=_ALONG_X)], 0.02),
        ("can", [ObjectPart(name="body", geom_type=cyl, size_m=(0.033, 0.061))], 0.35),
        ("book", [ObjectPart(name="body", geom_type="box", size_m=(0.012, 0.075, 0.105))], 0.4),
        ("remote", [ObjectPart(name="body", geom_type="box", size_m=(0.09, 0.025, 0.011))], 0.12),
        ("donut", _ring("seg", 0.035, 0.015, 10), 0.08),
        ("hammer", [ObjectPart(name="handle", geom_type=cyl, size_m=(0.014, 0.08), quat_wxyz=_ALONG_X),
                    ObjectPart(name="head", geom_type="box", size_m=(0.015, 0.05, 0.015), pos_m=(0.09, 0, 0))], 0.5),
        ("screwdriver", [ObjectPart(name="grip", geom_type="capsule", size_m=(0.016, 0.04), quat_wxyz=_ALONG_X),
                         ObjectPart(name="shaft", geom_type=cyl, size_m=(0.004, 0.05), quat_wxyz=_ALONG_X,
                                    pos_m=(0.09, 0, 0))], 0.1),
        ("pear", [ObjectPart(name="bottom", geom_type="sphere", size_m=(0.035,)),
                  ObjectPart(name="top", geom_type="sphere", size_m=(0.022,), pos_m=(0, 0, 0.045))], 0.18),
        ("cup", [_frustum("body", 0.03, 0.04, 0.1, -0.05)], 0.1),
    ]
    return [_finish(f"novel-{name}", name, "procedural novel", parts, rng, mass) for name, parts, mass in specs]


__all__ = ["SIDE_RANGE_M", "TRAIN_KINDS", "novel_objects", "training_object", "training_objects"]
