"""Graspable objects built only from MuJoCo primitives, each part labelled with a UMD affordance.

Primitives keep contacts exact and cheap (no convex hulls of concave meshes), so a cup is a base
disc and a ring of wall slabs, a chain a rigid coil of capsules. A user's own mesh enters as "mesh"
parts (`sim/mesh_objects.py`: convex pieces that collide, the original mesh that is seen).
Conventions: sizes in the data
are measured full dimensions in cm, converted once to MuJoCo half-sizes in metres; boxes listed
as "a x b x c" keep that order as x, y, z; long objects ("Ø d x L") and tools lie along x with
the handle at negative x; open vessels stand upright with their opening at +z.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import QuatWXYZ as Quat
from handoverkit.core.geometry import Vec3, axis_angle_to_quat, quat_multiply, quat_to_matrix
from handoverkit.core.registry import Registry

RGBA = tuple[float, float, float, float]


class Affordance(str, Enum):
    """Part labels of the UMD part-affordance dataset."""

    GRASP = "grasp"
    WRAP_GRASP = "wrap-grasp"
    CUT = "cut"
    SCOOP = "scoop"
    CONTAIN = "contain"
    POUND = "pound"
    SUPPORT = "support"


_SIZE_LEN = {"box": 3, "sphere": 1, "capsule": 2, "cylinder": 2, "ellipsoid": 3}


@dataclass(frozen=True, eq=False)
class MeshGeometry:
    """The triangles of a "mesh" part, in the part frame (metres). Compared by identity."""

    vertices: NDArray[np.float64]  # N x 3
    faces: NDArray[np.int32]  # M x 3 vertex indices

    def __post_init__(self) -> None:
        v, f = np.asarray(self.vertices), np.asarray(self.faces)
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.all(np.isfinite(v)):
            raise ConfigError(f"a mesh needs at least 4 finite 3-D vertices, got an array of shape {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.min() < 0 or f.max() >= len(v):
            raise ConfigError(f"a mesh needs triangles indexing its {len(v)} vertices, got an array of shape {f.shape}")

    @property
    def volume_m3(self) -> float:
        """Enclosed volume (meaningful for closed meshes such as convex pieces)."""
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        return float(abs(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


@dataclass(frozen=True, kw_only=True)
class ObjectPart:
    """One primitive (or mesh) of an object, placed in the object frame."""

    name: str
    geom_type: str  # MuJoCo geom type name: "box", "sphere", "capsule", "cylinder", "ellipsoid", "mesh"
    size_m: tuple[float, ...] = ()  # MuJoCo half-size convention; none for a mesh
    pos_m: Vec3 = (0.0, 0.0, 0.0)  # in the object frame
    quat_wxyz: Quat = (1.0, 0.0, 0.0, 0.0)
    affordance: Affordance = Affordance.GRASP
    rgba: RGBA | None = None  # None: the object's colour
    density_ratio: float = 1.0  # relative to the object's other parts: a steel head on a wooden handle
    mesh: MeshGeometry | None = None  # the triangles of a "mesh" part
    collides: bool = True  # False: seen only (no contacts, no mass), e.g. a concave mesh shown as it is
    visible: bool = True  # False: collides only (hidden in geom group 3), e.g. a convex piece of that mesh

    def __post_init__(self) -> None:
        if not (self.collides or self.visible):
            raise ConfigError(f"part {self.name!r} neither collides nor is visible")
        if self.geom_type == "mesh" or self.mesh is not None:
            if self.geom_type != "mesh" or self.mesh is None:
                raise ConfigError(f"part {self.name!r}: a mesh part needs geom_type 'mesh' and its mesh")
        elif self.geom_type not in _SIZE_LEN:
            raise ConfigError(f"part {self.name!r}: geom type {self.geom_type!r}; "
                              f"accepted: {', '.join(_SIZE_LEN)}, mesh")
        else:
            n = _SIZE_LEN[self.geom_type]
            if len(self.size_m) != n or min(self.size_m) <= 0:
                raise ConfigError(f"part {self.name!r}: a {self.geom_type} needs {n} positive sizes, "
                                  f"got {self.size_m}")
        if self.density_ratio <= 0:
            raise ConfigError(f"part {self.name!r}: density_ratio must be positive")

    @property
    def volume_m3(self) -> float:
        if self.mesh is not None:
            return self.mesh.volume_m3
        s = self.size_m
        if self.geom_type == "box":
            return 8.0 * s[0] * s[1] * s[2]
        if self.geom_type == "sphere":
            return 4.0 / 3.0 * math.pi * s[0] ** 3
        if self.geom_type == "capsule":
            return math.pi * s[0] ** 2 * 2.0 * s[1] + 4.0 / 3.0 * math.pi * s[0] ** 3
        if self.geom_type == "cylinder":
            return math.pi * s[0] ** 2 * 2.0 * s[1]
        return 4.0 / 3.0 * math.pi * s[0] * s[1] * s[2]


def primitive_half_extents(geom_type: str, size_m, rotation) -> np.ndarray:
    """Exact half-extents, along the parent axes, of a primitive rotated by `rotation` (3x3)."""
    R, s = np.asarray(rotation, dtype=float), np.asarray(size_m, dtype=float)
    if geom_type == "sphere":
        return np.full(3, s[0])
    if geom_type == "box":
        return np.abs(R) @ s
    if geom_type == "ellipsoid":
        return np.sqrt((R * R) @ (s * s))
    axis = np.abs(R[:, 2])  # capsules and cylinders run along their local z
    if geom_type == "capsule":
        return axis * s[1] + s[0]
    if geom_type == "cylinder":  # end discs: radius times the sine of the tilt of each world axis
        return axis * s[1] + s[0] * np.sqrt(np.clip(1.0 - axis * axis, 0.0, 1.0))
    raise ConfigError(f"no extents for geom type {geom_type!r}")


@dataclass(frozen=True, kw_only=True)
class ObjectModel:
    """A rigid graspable object: its parts share one free body."""

    name: str
    category: str
    source: str  # "soft-handover table I" | "affordance category" | "one-side box"
    parts: tuple[ObjectPart, ...]
    mass_kg: float
    rgba: RGBA
    dark_or_shiny: bool = False  # depth sensors lose readings on it
    # Where the giver holds it (object frame): the point its fingers close on, or that lies over the
    # open palm's centre. None: from the bounding box (the far -x end in the fingers, the -x end at
    # the base of the palm), as for every built-in object.
    grip_point_m: Vec3 | None = None

    def __post_init__(self) -> None:
        names = [p.name for p in self.parts]
        if not names or len(set(names)) != len(names):
            raise ConfigError(f"object {self.name!r} needs parts with unique names, got {names}")
        if self.mass_kg <= 0:
            raise ConfigError(f"object {self.name!r}: mass must be positive")
        if not any(p.collides for p in self.parts):
            raise ConfigError(f"object {self.name!r} needs at least one part that collides (and carries the mass)")
        if self.grip_point_m is not None and (len(self.grip_point_m) != 3 or not all(map(math.isfinite, self.grip_point_m))):
            raise ConfigError(f"object {self.name!r}: grip_point_m must be 3 finite numbers (x, y, z in metres, object "
                              f"frame), got {self.grip_point_m!r}")

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for p in self.parts:
            R = quat_to_matrix(np.array(p.quat_wxyz))
            if p.mesh is not None:
                pts = p.mesh.vertices @ R.T + np.array(p.pos_m)
                lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
                continue
            ext = primitive_half_extents(p.geom_type, p.size_m, R)
            lo, hi = np.minimum(lo, np.array(p.pos_m) - ext), np.maximum(hi, np.array(p.pos_m) + ext)
        return lo, hi

    @property
    def bounds_m(self) -> tuple[np.ndarray, np.ndarray]:
        """The low and high corners of the axis-aligned bounding box of all parts (object frame)."""
        return self._bounds()

    @property
    def size_m(self) -> Vec3:
        """Extents of the axis-aligned bounding box of all parts in the object frame."""
        lo, hi = self._bounds()
        return tuple(float(v) for v in hi - lo)  # type: ignore[return-value]

    @property
    def center_m(self) -> Vec3:
        lo, hi = self._bounds()
        return tuple(float(v) for v in (hi + lo) / 2)  # type: ignore[return-value]

    @property
    def bottom_offset_m(self) -> float:
        """Height of the object frame origin above a surface the object rests on as modelled."""
        return float(-self._bounds()[0][2])


OBJECTS: Registry[ObjectModel] = Registry("object")

# Non-grasp parts come out a little darker so affordance regions are visible in renders.
_SHADE = {Affordance.GRASP: 1.0, Affordance.WRAP_GRASP: 1.0, Affordance.CONTAIN: 0.9}
_FRICTION = (1.0, 0.01, 0.001)


def add_object_body(parent: mujoco.MjsBody, model: ObjectModel, *, name: str = "object",
                    pos_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0), rgba=None) -> mujoco.MjsBody:
    """Add `model` as a free body; `rgba` recolours every visible part (e.g. for segmentation masks)."""
    meshes = [p for p in model.parts if p.mesh is not None]
    if not meshes:
        return _fill_body(parent.add_body(name=name, pos=list(pos_m), quat=list(quat_wxyz)), model, name, rgba)
    # Mesh assets belong to a spec, and a body has no handle on its spec: the object is built in a
    # spec of its own and attached, which copies its meshes over. The prefix keeps the copied names
    # apart; the body and what it holds get their plain names back (the meshes keep the prefix).
    child = mujoco.MjSpec()
    for p in meshes:
        assert p.mesh is not None
        mesh = child.add_mesh(name=f"{name}/{p.name}", uservert=p.mesh.vertices.ravel().tolist(),
                              userface=p.mesh.faces.ravel().tolist())
        if not p.collides:  # an open (non-watertight) mesh has no volume: its inertia from its surface
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    _fill_body(child.worldbody.add_body(name=name, pos=list(pos_m), quat=list(quat_wxyz)), model, name, rgba)
    prefix = f"{name}-meshes:"
    body = parent.add_frame().attach_body(child.body(name), prefix=prefix)
    for element in [body, *(e for kind in (mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_SITE)
                            for e in body.find_all(kind))]:
        element.name = element.name.removeprefix(prefix)
    return body


def _fill_body(body: mujoco.MjsBody, model: ObjectModel, name: str, rgba) -> mujoco.MjsBody:
    body.add_freejoint(name=f"{name}_free")
    # One density for the whole object (scaled per part) makes the compiled mass exactly mass_kg
    # while the inertia still follows the real shape. Parts that only show carry no mass.
    density = model.mass_kg / sum(p.volume_m3 * p.density_ratio for p in model.parts if p.collides)
    for p in model.parts:
        if rgba is not None:
            color = list(rgba)
        elif p.rgba is not None:
            color = list(p.rgba)
        else:
            k = _SHADE.get(p.affordance, 0.8)
            color = [model.rgba[0] * k, model.rgba[1] * k, model.rgba[2] * k, model.rgba[3]]
        kw: dict[str, Any] = {}
        if not p.collides:
            kw.update(contype=0, conaffinity=0)
        if not p.visible:  # hidden like the giver hand's collision geoms
            kw["group"], color = 3, color[:3] + [0.0]
        if p.mesh is not None:
            kw["meshname"] = f"{name}/{p.name}"
        size = list(p.size_m) + [0.0] * (3 - len(p.size_m))
        body.add_geom(name=f"{name}/{p.name}", type=getattr(mujoco.mjtGeom, "mjGEOM_" + p.geom_type.upper()),
                      size=size, pos=list(p.pos_m), quat=list(p.quat_wxyz), rgba=color, condim=4,
                      friction=list(_FRICTION), density=density * p.density_ratio if p.collides else 0.0, **kw)
    body.add_site(name=f"{name}/center", pos=list(model.center_m), size=[0.004, 0, 0], group=3)
    return body


# ---- building blocks, in measured full dimensions (cm) --------------------------------------
_A = Affordance
_CM = 0.01
_ID: Quat = (1.0, 0.0, 0.0, 0.0)


def _q(axis: Vec3, deg: float) -> Quat:
    q = axis_angle_to_quat(np.array(axis, dtype=float), math.radians(deg))
    return tuple(float(v) for v in q)  # type: ignore[return-value]


def _qmul(a: Quat, b: Quat) -> Quat:
    return tuple(float(v) for v in quat_multiply(np.array(a), np.array(b)))  # type: ignore[return-value]


_ALONG_X = _q((0, 1, 0), 90)  # turns a capsule/cylinder axis (local z) onto x
_ALONG_Y = _q((1, 0, 0), 90)


def _mk(name, gtype, half_cm, pos, quat, aff, **kw) -> ObjectPart:
    return ObjectPart(name=name, geom_type=gtype, size_m=tuple(h * _CM for h in half_cm),
                      pos_m=tuple(c * _CM for c in pos), quat_wxyz=quat, affordance=aff, **kw)


def _box(name, dims, pos=(0, 0, 0), quat=_ID, aff=_A.GRASP, **kw):
    return _mk(name, "box", [d / 2 for d in dims], pos, quat, aff, **kw)


def _sphere(name, diameter, pos=(0, 0, 0), aff=_A.GRASP, **kw):
    return _mk(name, "sphere", [diameter / 2], pos, _ID, aff, **kw)


def _ellipsoid(name, dims, pos=(0, 0, 0), quat=_ID, aff=_A.GRASP, **kw):
    return _mk(name, "ellipsoid", [d / 2 for d in dims], pos, quat, aff, **kw)


def _cyl(name, diameter, length, pos=(0, 0, 0), quat=_ID, aff=_A.GRASP, **kw):
    return _mk(name, "cylinder", [diameter / 2, length / 2], pos, quat, aff, **kw)


def _rod(name, p0, p1, diameter, aff=_A.GRASP, **kw):
    """Capsule whose segment runs from p0 to p1 (the round ends stick out by the radius)."""
    p0, p1 = np.array(p0, float), np.array(p1, float)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    axis = np.cross([0.0, 0.0, 1.0], d / length)
    angle = math.atan2(float(np.linalg.norm(axis)), float(d[2] / length))
    # Along +z or -z no turn is needed: a capsule is symmetric end to end.
    quat = _q(tuple(axis), math.degrees(angle)) if np.linalg.norm(axis) > 1e-9 else _ID
    return _mk(name, "capsule", [diameter / 2, length / 2], tuple((p0 + p1) / 2), quat, aff, **kw)


def _bar(name, p0, p1, width, thick, z=0.0, aff=_A.GRASP, **kw):
    """Flat box lying in the x-y plane from p0 to p1 (2-D points)."""
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    pos = ((p0[0] + p1[0]) / 2, (p0[1] + p1[1]) / 2, z)
    yaw = _q((0, 0, 1), math.degrees(math.atan2(dy, dx)))
    return _box(name, (math.hypot(dx, dy), width, thick), pos, yaw, aff, **kw)


def _vessel(d_top, d_bottom, height, wall, base, *, bottom=(0.0, 0.0, 0.0), n=12, prefix="",
            wall_aff=_A.WRAP_GRASP, base_aff=_A.CONTAIN, **kw) -> list[ObjectPart]:
    """Open vessel: a base disc and n (possibly flared) wall slabs, its outer rim touching d_top.

    Walls are centred half a step off the axes so slab corners, not faces, sit on the x and y
    axes: the bounding box then spans exactly d_top.
    """
    c = math.cos(math.pi / n)
    a_b, a_t = d_bottom / 2 * c, d_top / 2 * c  # outer apothems of the wall polygon
    slant = math.hypot(a_t - a_b, height)
    tilt = math.atan2(a_t - a_b, height)
    inward = (-height / slant, (a_t - a_b) / slant)  # (radial, z) normal of the outer face
    rc, zc = (a_b + a_t) / 2 + wall / 2 * inward[0], height / 2 + wall / 2 * inward[1]
    width = 2 * a_t * math.tan(math.pi / n)  # covers the rim; slabs overlap lower down
    bx, by, bz = bottom
    parts = [_cyl(f"{prefix}base", 2 * (a_b - wall / 2), base, (bx, by, bz + base / 2), aff=base_aff, **kw)]
    for i in range(n):
        th = (i + 0.5) * 2 * math.pi / n
        quat = _qmul(_q((0, 0, 1), math.degrees(th)), _q((0, 1, 0), math.degrees(tilt)))
        pos = (bx + rc * math.cos(th), by + rc * math.sin(th), bz + zc)
        parts.append(_box(f"{prefix}wall-{i}", (wall, width, slant), pos, quat, wall_aff, **kw))
    return parts


def _brick(dims, pitch=1.6, stud_h=0.4) -> list[ObjectPart]:
    """Toy brick with studs on top; the studs are inside the listed height."""
    dx, dy, dz = dims
    nx, ny = max(1, int(dx // pitch)), max(1, int(dy // pitch))
    d = 0.6 * min(dx / nx, dy / ny)
    parts = [_box("body", (dx, dy, dz - stud_h), (0, 0, -stud_h / 2))]
    for i in range(nx):
        for j in range(ny):
            pos = (-dx / 2 + (i + 0.5) * dx / nx, -dy / 2 + (j + 0.5) * dy / ny, dz / 2 - stud_h / 2)
            parts.append(_cyl(f"stud-{i}-{j}", d, stud_h, pos))
    return parts


def _loop(prefix, cx, cy, hx, hy, diameter) -> list[ObjectPart]:
    corners = [(cx - hx, cy - hy, 0), (cx + hx, cy - hy, 0), (cx + hx, cy + hy, 0), (cx - hx, cy + hy, 0)]
    return [_rod(f"{prefix}-{k}", corners[k], corners[(k + 1) % 4], diameter) for k in range(4)]


def _coil(radius, link_d, layers=2, n=8) -> list[ObjectPart]:
    """A chain heaped into a rigid coil: stacked polygons of capsule links plus two across."""
    parts, step = [], link_d * 0.85  # layers sink a little into each other, as a heap does
    z0 = -(link_d + layers * step) / 2  # centred, like the other objects
    for layer in range(layers):
        z, off = z0 + link_d / 2 + layer * step, layer * math.pi / n
        angles = [off + 2 * math.pi * k / n for k in range(n)]
        pts = [(radius * math.cos(a), radius * math.sin(a), z) for a in angles]
        parts += [_rod(f"link-{layer}-{k}", pts[k], pts[(k + 1) % n], link_d) for k in range(n)]
    z = z0 + link_d / 2 + layers * step
    parts += [_rod("link-across-0", (-radius * 0.7, -1.0, z), (radius * 0.7, 1.0, z), link_d),
              _rod("link-across-1", (-1.0, radius * 0.7, z), (1.0, -radius * 0.7, z), link_d)]
    return parts


def _add(name, category, source, mass_g, rgba, parts, dark_or_shiny=False) -> None:
    OBJECTS.add(name, ObjectModel(name=name, category=category, source=source, parts=tuple(parts),
                                  mass_kg=mass_g / 1000.0, rgba=rgba, dark_or_shiny=dark_or_shiny))


# ---- the 19 objects of the soft-handover paper's Table I -------------------------------------
_T1 = "soft-handover table I"
_YELLOW, _BLUE, _GREEN = (0.95, 0.8, 0.1, 1), (0.1, 0.3, 0.85, 1), (0.2, 0.65, 0.25, 1)
_PINK, _RED, _ORANGE = (0.95, 0.45, 0.7, 1), (0.85, 0.12, 0.12, 1), (0.98, 0.55, 0.1, 1)

_add("banana", "fruit", _T1, 66, (0.95, 0.85, 0.25, 1), [
    _rod("stem-end", (-7.7, 2.1, 0), (-2.6, 0, 0), 3.6),
    _rod("middle", (-2.6, 0, 0), (2.6, 0, 0), 3.6),
    _rod("tip-end", (2.6, 0, 0), (7.7, 2.1, 0), 3.6)])
_add("yellow-lego", "toy-brick", _T1, 12.7, _YELLOW, _brick((3.2, 4.3, 3.2)))
_add("blue-lego", "toy-brick", _T1, 26.9, _BLUE, _brick((9.6, 3.2, 4.3)))
_add("clamps", "tool", _T1, 59, (0.12, 0.12, 0.13, 1), [  # a spring clamp lying flat, jaws at +y
    _box("jaws", (3.0, 4.5, 2.7), (0, 3.5, 0)), _cyl("pivot", 3.0, 2.2, (0, 1.0, 0)),
    _bar("handle-left", (-0.8, 1.0), (-3.95, -5.5), 1.2, 1.8),
    _bar("handle-right", (0.8, 1.0), (3.95, -5.5), 1.2, 1.8)], dark_or_shiny=True)
_add("tennis-ball", "ball", _T1, 58, (0.8, 0.9, 0.2, 1), [_sphere("ball", 6.47)])
_add("badge-holder", "stationery", _T1, 25, (0.85, 0.9, 0.95, 0.6), [  # clear plastic sleeve
    _box("sleeve", (8.0, 8.7, 0.2), (0, -0.5, 0)), _box("clip", (2.0, 1.0, 0.2), (0, 4.35, 0))],
    dark_or_shiny=True)
_add("soft-dice", "toy", _T1, 9, (0.95, 0.95, 0.9, 1), [_box("cube", (5.5, 5.5, 5.5))])
_add("smarties", "food-tube", _T1, 12, (0.55, 0.2, 0.7, 1), [_cyl("tube", 1.8, 22.8, quat=_ALONG_X)])
_add("toy-plush", "toy", _T1, 50, (0.65, 0.45, 0.3, 1), [  # a sitting bear, facing +y
    _ellipsoid("body", (8.0, 8.4, 7.0), (0, -0.8, -2.5)),
    _ellipsoid("head", (6.6, 6.0, 5.6), (0, 0, 2.2)),
    _ellipsoid("ear-left", (1.8, 1.2, 2.0), (-2.5, 0, 5.0)),
    _ellipsoid("ear-right", (1.8, 1.2, 2.0), (2.5, 0, 5.0)),
    _ellipsoid("arm-left", (2.2, 2.4, 4.0), (-3.9, 0.2, -1.8)),
    _ellipsoid("arm-right", (2.2, 2.4, 4.0), (3.9, 0.2, -1.8)),
    _ellipsoid("foot-left", (2.6, 4.0, 2.0), (-2.2, 4.0, -5.0)),
    _ellipsoid("foot-right", (2.6, 4.0, 2.0), (2.2, 4.0, -5.0)),
    _sphere("tail", 2.0, (0, -5.0, -4.0))])
# 111.5 cm of chain heaped into a rigid ~10 cm coil: the links do not move relative to each other.
_add("plastic-chain", "chain", _T1, 98, _RED, _coil(4.4, 1.2))
_add("golf-ball", "ball", _T1, 46, (0.97, 0.97, 0.97, 1), [_sphere("ball", 4.27)])
_add("green-cup", "cup", _T1, 15.1, _GREEN, _vessel(6.5, 5.5, 6.7, 0.2, 0.2, bottom=(0, 0, -3.35)))
_add("pink-lego", "toy-brick", _T1, 12.8, _PINK, _brick((3.2, 2.3, 6.4)))
_add("marker", "stationery", _T1, 10, (0.08, 0.08, 0.08, 1), [
    _cyl("barrel", 1.15, 10.2, (-1.75, 0, 0), _ALONG_X), _cyl("cap", 1.15, 3.5, (5.1, 0, 0), _ALONG_X)],
    dark_or_shiny=True)
_add("foam-brick", "toy", _T1, 8.7, (0.9, 0.3, 0.2, 1), [_box("brick", (3.0, 2.7, 16.6))])
_add("lime", "fruit", _T1, 70, (0.45, 0.75, 0.2, 1), [_ellipsoid("fruit", (6.7, 5.0, 5.0))])
_add("red-cup", "cup", _T1, 21, _RED, _vessel(7.5, 6.2, 6.8, 0.2, 0.2, bottom=(0, 0, -3.4)))
_add("box", "box", _T1, 27, (0.72, 0.56, 0.36, 1), [_box("box", (4.0, 7.0, 10.5))])
_add("orange", "fruit", _T1, 47, _ORANGE, [_sphere("fruit", 7.3)])

# ---- one object per UMD affordance category ---------------------------------------------------
_AC = "affordance category"
_STEEL, _WOOD, _BLACK = (0.75, 0.77, 0.8, 1), (0.72, 0.52, 0.3, 1), (0.12, 0.12, 0.12, 1)

_add("bottle", "bottle", _AC, 550, (0.6, 0.8, 0.95, 0.6), [  # a full 0.5 l PET bottle, standing
    _cyl("body", 6.5, 15.5, (0, 0, -2.75), aff=_A.WRAP_GRASP),
    _cyl("shoulder", 4.6, 2.0, (0, 0, 6.0), aff=_A.WRAP_GRASP),
    _cyl("neck", 2.6, 1.8, (0, 0, 7.9)),
    _cyl("cap", 3.0, 1.7, (0, 0, 9.65), rgba=(0.1, 0.3, 0.8, 1))], dark_or_shiny=True)
# The contents go in the walls; a hand takes a bowl from below, around its foot.
_add("bowl", "bowl", _AC, 350, (0.93, 0.93, 0.9, 1), [
    _cyl("foot", 7.0, 0.8, (0, 0, -2.85), aff=_A.WRAP_GRASP),
    *_vessel(15.0, 8.5, 5.7, 0.5, 0.5, bottom=(0, 0, -2.45), wall_aff=_A.CONTAIN)])
_add("paper-cup", "cup", _AC, 12, (0.96, 0.94, 0.88, 1),
     _vessel(8.0, 5.6, 9.0, 0.15, 0.15, bottom=(0, 0, -4.5)))
_add("hammer", "hammer", _AC, 450, _WOOD, [
    _box("handle", (25.5, 2.8, 2.0), (-2.25, 0, -0.4)),
    _box("head", (3.0, 8.0, 2.8), (13.5, -0.5, 0), aff=_A.POUND, rgba=_STEEL, density_ratio=10),
    _cyl("face", 2.8, 1.5, (13.5, 4.25, 0), _ALONG_Y, aff=_A.POUND, rgba=_STEEL, density_ratio=10)])
_add("knife", "knife", _AC, 60, _BLACK, [
    _box("handle", (10.0, 2.0, 1.6), (-6.0, 0, 0)),
    _box("blade", (12.5, 2.6, 0.2), (4.75, 0, -0.7), aff=_A.CUT, rgba=_STEEL, density_ratio=5)],
    dark_or_shiny=True)
_add("ladle", "ladle", _AC, 120, _STEEL, [  # handle climbs from the table to the bowl's rim
    _rod("handle", (-14.5, 0, -1.5), (6.8, 0, 1.6), 1.0),
    *_vessel(8.5, 5.0, 4.0, 0.15, 0.15, bottom=(10.75, 0, -2.0), n=10, prefix="bowl-",
             wall_aff=_A.SCOOP)], dark_or_shiny=True)
_add("mallet", "mallet", _AC, 450, _WOOD, [
    _cyl("handle", 2.5, 24.5, (-2.75, 0, -1.75), _ALONG_X),
    _cyl("head", 6.0, 10.0, (12.0, 0, 0), _ALONG_Y, aff=_A.POUND, rgba=_BLACK, density_ratio=1.8)])
_add("mug", "mug", _AC, 300, (0.2, 0.35, 0.7, 1), [
    *_vessel(8.0, 8.0, 9.5, 0.5, 0.6, bottom=(0, 0, -4.75), wall_aff=_A.CONTAIN),
    _rod("handle-top", (-3.7, 0, 2.8), (-6.3, 0, 2.8), 0.9),
    _rod("handle-side", (-6.3, 0, 2.8), (-6.3, 0, -2.6), 0.9),
    _rod("handle-bottom", (-6.3, 0, -2.6), (-3.7, 0, -2.6), 0.9)])
_BLADE = dict(aff=_A.CUT, rgba=_STEEL, density_ratio=6)
_add("scissors", "scissors", _AC, 80, (0.95, 0.45, 0.1, 1), [  # slightly open, lying flat
    _box("blade-lower", (11.5, 1.4, 0.2), (5.25, -0.25, -0.25), _q((0, 0, 1), -3), **_BLADE),
    _box("blade-upper", (11.5, 1.4, 0.2), (5.25, 0.25, -0.05), _q((0, 0, 1), 3), **_BLADE),
    _cyl("pivot", 0.9, 0.6, (0, 0, -0.05), rgba=_STEEL),
    _rod("shank-left", (-0.3, 0.3, 0), (-4.1, 1.6, 0), 0.7),
    _rod("shank-right", (-0.3, -0.3, 0), (-4.1, -1.6, 0), 0.7),
    *_loop("loop-left", -6.3, 2.0, 2.2, 1.3, 0.7), *_loop("loop-right", -6.3, -2.0, 2.2, 1.3, 0.7)],
    dark_or_shiny=True)
_add("scoop", "scoop", _AC, 90, _STEEL, [  # flour scoop: a trough open towards +x
    _box("trough-base", (8.5, 6.4, 0.2), (5.75, 0, -1.5), aff=_A.SCOOP),
    _box("trough-left", (8.5, 0.2, 3.2), (5.75, 3.1, 0), aff=_A.SCOOP),
    _box("trough-right", (8.5, 0.2, 3.2), (5.75, -3.1, 0), aff=_A.SCOOP),
    _box("trough-back", (0.2, 6.4, 3.2), (1.6, 0, 0), aff=_A.SCOOP),
    _rod("handle", (-9.2, 0, -0.8), (1.5, 0, 1.0), 1.6)], dark_or_shiny=True)
_add("spatula", "spatula", _AC, 80, _BLACK, [
    _box("handle", (16.0, 2.2, 1.4), (-7.0, 0, 0)), _box("neck", (2.0, 1.5, 0.3), (1.75, 0, -0.55)),
    _box("blade", (12.5, 8.0, 0.2), (8.75, 0, -0.6), aff=_A.SUPPORT, rgba=_STEEL)])
_add("spoon", "spoon", _AC, 50, _STEEL, [
    _box("handle", (13.5, 1.3, 0.3), (-2.75, 0, -0.35)),
    _ellipsoid("bowl", (7.0, 4.2, 1.0), (7.0, 0, 0), aff=_A.SCOOP)], dark_or_shiny=True)

# ---- boxes a parallel-jaw gripper can take across one side only (8 cm aperture) ---------------
_SIDE = "one-side box"
_add("side-box-long", "box", _SIDE, 150, (0.7, 0.55, 0.35, 1), [_box("box", (6.0, 9.0, 20.0))])
_add("side-box-flat", "box", _SIDE, 120, (0.6, 0.6, 0.55, 1), [_box("box", (5.0, 12.0, 16.0))])
# Four more, so that the parallel-jaw seed's user study has its six one-side boxes (sizes are ours).
_add("side-box-tall", "box", _SIDE, 140, (0.45, 0.6, 0.75, 1), [_box("box", (5.5, 10.0, 18.0))])
_add("side-box-thin", "box", _SIDE, 90, (0.75, 0.4, 0.4, 1), [_box("box", (3.0, 12.0, 15.0))])
_add("side-box-wide", "box", _SIDE, 160, (0.5, 0.7, 0.45, 1), [_box("box", (7.0, 11.0, 13.0))])
_add("side-box-slim", "box", _SIDE, 110, (0.8, 0.75, 0.5, 1), [_box("box", (4.0, 9.0, 22.0))])
