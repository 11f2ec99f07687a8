"""Objects from a user's own mesh files (.obj, .stl or .ply, watertight or not, in any unit, any axes).

`mesh_object(path, ...)` loads the mesh (trimesh), turns it so that its `up_axis` points up (+z,
then an extra `rotation_deg`), scales it (`scale`, or `size_m`: its longest side), centres its
bounding box on the object frame and returns an `ObjectModel` of two kinds of "mesh" part: the
original triangles, which are seen (and cast the depth readings) but do not collide, and a convex
decomposition of them (V-HACD, through vhacdx), hidden, which collides and carries the mass, each
piece placed at its own centre (the judges and the receiver read where a part is from its `pos_m`).
MuJoCo collides every mesh as its convex hull, so a concave shape such as a cup needs the pieces:
its hull alone would be a closed solid. As with the built-in objects, an open vessel stands with
its opening at +z and a long tool lies along x (handle at -x).

Affordances per part: `parts=[("handle.obj", "grasp"), ("head.obj", "pound")]` (part files in
one frame), or one OBJ whose groups, objects or materials (`g`, `o`, `usemtl`) are named after UMD
affordances: its faces under each name form one part, or one PLY whose faces carry a `label` (or
`affordance`) property of UMD ids (1 grasp, 2 cut, 3 scoop, 4 contain, 5 pound, 6 support, 7
wrap-grasp). Otherwise every part has `affordance`.
Mass: `mass_kg`, or `density_kg_m3` times the volume (of the mesh if watertight, else of its
convex hull, said so in the notes of `load_mesh_object`).

A mesh with small holes only (a scan's gaps, a few missing triangles: each hole's edge shorter than
half the mesh's longest side) is closed, a fan from each hole's centre, for its convex pieces and
its volume: V-HACD fills the inside of a closed mesh, and of an open one only a shell, so that a
scanned banana with a hole would rest on slivers and roll. A larger opening (a cup's rim, a
tube's ends) stays open. The visual mesh is always the file's triangles, those wound against their
neighbours (a scan's flipped faces) turned to match them.

Register the result to use it in any scene (`compose(scene, object=name)`, `--object name`), or
write an object file (`sim/object_files.py`, `handoverkit object add`):

    OBJECTS.add("my-mug", mesh_object("mug.obj", name="my-mug", size_m=0.12, mass_kg=0.3, up_axis="+y"))

The decomposition takes seconds for a mesh of some thousand triangles; it is cached on disk, keyed
by the scaled mesh and the settings, under $HANDOVERKIT_CACHE_DIR (default ~/.cache/handoverkit).
"""
from __future__ import annotations

import hashlib
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import NUM_AFFORDANCE_CLASSES, UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.sim.objects import RGBA, Affordance, MeshGeometry, ObjectModel, ObjectPart

MESH_SUFFIXES = (".obj", ".stl", ".ply")
DESCRIPTION_SUFFIXES = (".xml", ".urdf")  # an MJCF or URDF file of one object (its first body and those below it)
ACCEPTED_SUFFIXES = MESH_SUFFIXES + DESCRIPTION_SUFFIXES
DECOMPOSITIONS = ("vhacd", "hull")  # convex pieces (V-HACD), or the mesh's one convex hull (convex shapes)
# The axis of the file that points up, and the turn that puts it on +z.
UP_AXES = {"+z": ((1, 0, 0), 0.0), "-z": ((1, 0, 0), 180.0), "+y": ((1, 0, 0), 90.0), "-y": ((1, 0, 0), -90.0),
           "+x": ((0, 1, 0), -90.0), "-x": ((0, 1, 0), 90.0)}
# Without size_m or scale the mesh's units are taken as metres; a longest side outside this range is
# no hand-held object and almost surely another unit (a mesh in millimetres, say).
SIDE_RANGE_M = (0.005, 2.0)
DEFAULT_MASS_KG = 0.1
# A hole whose edge is shorter than this times the mesh's longest side is closed for the convex
# pieces and the volume; a longer one is an opening (a cup's rim) and stays open.
SMALL_HOLE_FRACTION = 0.5
VOXELS = 100_000  # V-HACD's voxel resolution: about 2 mm voxels on a 10 cm object

Piece = tuple[NDArray[np.float64], NDArray[np.int32]]


@dataclass(frozen=True, kw_only=True)
class LoadedMesh:
    """An object made from mesh files, with what a user should know about them."""

    model: ObjectModel
    watertight: bool  # every part's mesh is closed
    volume_m3: float  # of the meshes, or of the convex hull of each one that is not closed
    pieces: int  # convex pieces that collide
    notes: tuple[str, ...]  # one line each: an open mesh, the volume taken from its hull


def mesh_object(path: str | os.PathLike[str] | None = None, **settings) -> ObjectModel:
    """An object from the mesh file at `path` (or the `parts`); raises ConfigError naming the file
    for bad input. The settings are `load_mesh_object`'s."""
    return load_mesh_object(path, **settings).model


def load_mesh_object(path: str | os.PathLike[str] | None = None, *,
                     parts: Sequence[tuple[str | os.PathLike[str], Affordance | str]] = (), name: str | None = None,
                     size_m: float | None = None, scale: float | None = None, mass_kg: float | None = None,
                     density_kg_m3: float | None = None, affordance: Affordance | str = Affordance.GRASP,
                     up_axis: str = "+z", rotation_deg: Sequence[float] = (0.0, 0.0, 0.0),
                     grip_point_m: Sequence[float] | None = None, rgba: RGBA = (0.7, 0.7, 0.72, 1.0),
                     category: str = "mesh", dark_or_shiny: bool = False, decomposition: str = "vhacd",
                     max_pieces: int = 16, cache: bool = True) -> LoadedMesh:
    """The object and its notes. path: one mesh file (its parts labelled by OBJ group names that
    are UMD affordances, else all `affordance`); parts: (file, affordance) pairs in one frame, in
    place of path; name: default the (first) file's stem, lower case, with dashes; up_axis: the
    file's axis that points up ("+z", "-z", "+y", "-y", "+x", "-x"); rotation_deg: a further
    x, y, z turn (extrinsic, degrees); size_m: scale so the longest side is this; scale: a factor
    (0.001 for millimetres); neither: the units are metres; mass_kg or density_kg_m3 (neither:
    0.1 kg); grip_point_m: where the giver holds it, in the object frame (after the turn, the
    scale and the centring; default: from its bounding box); rgba: its colour (red, green, blue,
    opacity in [0, 1]); category: a UMD category ("hammer",
    "mug", ...) for the robot-to-human rules; decomposition: "vhacd" (up to max_pieces convex
    pieces) or "hull" (one convex hull per part, for convex shapes); cache: keep the pieces on disk."""
    if (path is None) == (not parts):
        raise ConfigError("a mesh object needs one mesh file or a list of part files with their affordances, "
                          f"got {'both' if path is not None else 'neither'}")
    files = [(Path(path), _affordance(affordance, str(path)))] if path is not None else [
        (Path(f), _affordance(a, str(f))) for f, a in parts]
    what = f"mesh file {str(files[0][0])!r}" if len(files) == 1 else f"mesh object of {len(files)} part files"
    _check_settings(what, size_m, scale, mass_kg, density_kg_m3, up_axis, rotation_deg, grip_point_m,
                    decomposition, max_pieces, rgba)
    loaded: list[tuple[str, Affordance, NDArray[np.float64], NDArray[np.int32], Path]] = []
    for file, aff in files:
        loaded += [(label, a, v, f, file) for label, a, v, f in _read_parts(file, aff)]
    R = _turn(up_axis, rotation_deg)
    allv = np.vstack([v for _, _, v, _, _ in loaded]) @ R.T
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    extent = hi - lo
    if extent.min() <= 1e-6 * extent.max():
        raise ConfigError(f"{what} is degenerate: its vertices lie in one plane or line "
                          f"(extents {extent.tolist()}); an object needs a mesh with thickness")
    factor = size_m / float(extent.max()) if size_m is not None else (scale if scale is not None else 1.0)
    longest = float(extent.max()) * factor
    if size_m is None and not SIDE_RANGE_M[0] <= longest <= SIDE_RANGE_M[1]:
        given = f" at scale {scale:g}" if scale is not None else " in its units taken as metres"
        raise ConfigError(f"{what} is {longest:g} m long{given}, which is no hand-held object (accepted "
                          f"{SIDE_RANGE_M[0]:g}-{SIDE_RANGE_M[1]:g} m); a mesh in millimetres or centimetres: pass "
                          "size_m= (its longest side in metres) or scale= (0.001 for millimetres)")
    centre = (lo + hi) / 2
    model_parts: list[ObjectPart] = []
    notes: list[str] = []
    watertight, volume, single = True, 0.0, len(loaded) == 1
    for label, aff, v, f, file in loaded:
        v = (v @ R.T - centre) * factor
        sv, sf, holes = _close_small_holes(v, f)  # the solid the pieces and the volume are of
        closed, vol = _volume(sv, sf)
        watertight &= closed and not holes
        volume += vol
        where = file.name if len(loaded) == len(files) else f"{file.name} ({label})"
        if holes:
            notes.append(f"{where} is not watertight: {holes} small hole{'s' if holes > 1 else ''} (a rim under "
                         f"{SMALL_HOLE_FRACTION:g} x its longest side) closed for its convex pieces and its volume, "
                         "drawn from both sides")
        elif not closed:
            notes.append(f"{where} is not watertight (open, or with holes): drawn from both sides, collides as convex "
                         "pieces" + (", its volume (for the mass from the density) that of its convex hull"
                                     if density_kg_m3 is not None else ""))
        base = "" if single else f"{label}-"
        if decomposition == "hull":
            pieces = [_hull(v)]
        else:
            pieces = _cached_vhacd(sv, sf, max_pieces) if cache else _vhacd(sv, sf, max_pieces)
        model_parts.append(ObjectPart(name=f"{base}visual", geom_type="mesh", mesh=MeshGeometry(*_two_sided(v, f)),
                                      collides=False, affordance=aff))
        for i, (pv, pf) in enumerate(pieces):  # each piece at its own centre
            c = (pv.min(axis=0) + pv.max(axis=0)) / 2
            model_parts.append(ObjectPart(name=f"{base}piece-{i}", geom_type="mesh", mesh=MeshGeometry(pv - c, pf),
                                          pos_m=(float(c[0]), float(c[1]), float(c[2])), visible=False, affordance=aff))
    mass = mass_kg if mass_kg is not None else (density_kg_m3 * volume if density_kg_m3 is not None else DEFAULT_MASS_KG)
    if not (math.isfinite(mass) and mass > 0):
        raise ConfigError(f"{what}: a mass of {mass!r} kg from the density; give a positive density or mass_kg")
    name = name or _slug(files[0][0].stem)
    grip = None if grip_point_m is None else tuple(float(x) for x in grip_point_m)
    model = ObjectModel(name=name, category=category, source="mesh file", parts=tuple(model_parts), mass_kg=float(mass),
                        rgba=tuple(float(c) for c in rgba), dark_or_shiny=dark_or_shiny,  # type: ignore[arg-type]
                        grip_point_m=grip)  # type: ignore[arg-type]
    return LoadedMesh(model=model, watertight=watertight, volume_m3=volume,
                      pieces=sum(p.collides for p in model_parts), notes=tuple(notes))


def _slug(stem: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", stem.lower()).strip("-") or "mesh"


def _affordance(value: Affordance | str, where: str) -> Affordance:
    try:
        return Affordance(value)
    except ValueError:
        raise ConfigError(f"mesh file {where!r}: affordance {value!r}; accepted: "
                          f"{', '.join(a.value for a in Affordance)}") from None


def _check_settings(what: str, size_m, scale, mass_kg, density, up_axis, rotation_deg, grip_point_m,
                    decomposition, max_pieces, rgba) -> None:
    def positive(x) -> bool:
        return isinstance(x, int | float) and math.isfinite(x) and x > 0

    if size_m is not None and scale is not None:
        raise ConfigError(f"{what}: give size_m (the longest side) or scale (a factor), not both")
    if size_m is not None and not positive(size_m):
        raise ConfigError(f"{what}: size_m must be a positive length in metres, got {size_m!r}")
    if scale is not None and not positive(scale):
        raise ConfigError(f"{what}: scale must be a positive factor, got {scale!r}")
    if mass_kg is not None and density is not None:
        raise ConfigError(f"{what}: give mass_kg or density_kg_m3, not both")
    if mass_kg is not None and not positive(mass_kg):
        raise ConfigError(f"{what}: mass_kg must be positive, got {mass_kg!r}")
    if density is not None and not positive(density):
        raise ConfigError(f"{what}: density_kg_m3 must be positive, got {density!r}")
    if up_axis not in UP_AXES:
        raise ConfigError(f"{what}: up axis {up_axis!r}; accepted: {', '.join(UP_AXES)}")
    if len(rotation_deg) != 3 or not all(math.isfinite(float(a)) for a in rotation_deg):
        raise ConfigError(f"{what}: rotation_deg must be 3 finite angles (x, y, z in degrees), got {rotation_deg!r}")
    if grip_point_m is not None and (len(grip_point_m) != 3 or not all(math.isfinite(float(x)) for x in grip_point_m)):
        raise ConfigError(f"{what}: grip_point_m must be 3 finite numbers (x, y, z in metres), got {grip_point_m!r}")
    if len(rgba) != 4 or not all(isinstance(c, int | float) and 0.0 <= c <= 1.0 for c in rgba):
        raise ConfigError(f"{what}: rgba must be 4 numbers in [0, 1] (red, green, blue, opacity), got {rgba!r}")
    if decomposition not in DECOMPOSITIONS:
        raise ConfigError(f"{what}: decomposition {decomposition!r}; accepted: {', '.join(DECOMPOSITIONS)}")
    if max_pieces < 1:
        raise ConfigError(f"{what}: max_pieces must be at least 1, got {max_pieces}")


def _turn(up_axis: str, rotation_deg: Sequence[float]) -> NDArray[np.float64]:
    """The rotation that puts `up_axis` on +z, then turns by the x, y, z angles (extrinsic)."""
    from scipy.spatial.transform import Rotation

    axis, deg = UP_AXES[up_axis]
    up = Rotation.from_rotvec(np.radians(deg) * np.asarray(axis, float))
    return np.asarray((Rotation.from_euler("xyz", np.asarray(rotation_deg, float), degrees=True) * up).as_matrix())


def _volume(v: NDArray[np.float64], f: NDArray[np.int32]) -> tuple[bool, float]:
    """Whether the mesh is closed, and its volume (that of its convex hull when it is not)."""
    import trimesh

    mesh = trimesh.Trimesh(v, f, process=False)
    if mesh.is_watertight:
        return True, float(abs(mesh.volume))
    return False, MeshGeometry(*_hull(v)).volume_m3


def _close_small_holes(v: NDArray[np.float64], f: NDArray[np.int32]) -> tuple[NDArray[np.float64], NDArray[np.int32], int]:
    """The mesh with its holes closed, each by a fan from its centre, and how many were closed:
    only when every hole is small (its edge under SMALL_HOLE_FRACTION of the longest side) and the
    result is watertight; else the mesh as it is and 0 (a closed mesh, a cup's rim, a boundary
    that is not simple loops)."""
    import trimesh

    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, inverse, counts = np.unique(np.sort(directed, axis=1), axis=0, return_inverse=True, return_counts=True)
    per_edge = counts[inverse.reshape(-1)]
    if not np.any(per_edge == 1) or np.any(per_edge > 2):
        return v, f, 0  # closed, or an edge shared by three triangles
    boundary = directed[per_edge == 1]
    following = dict(zip(boundary[:, 0].tolist(), boundary[:, 1].tolist(), strict=True))
    if len(following) < len(boundary):
        return v, f, 0  # two holes meet at a vertex
    limit = SMALL_HOLE_FRACTION * float(np.ptp(v, axis=0).max())
    caps: list[list[int]] = []
    centres: list[NDArray[np.float64]] = []
    while following:
        start = next(iter(following))
        loop = [start]
        while (nxt := following.pop(loop[-1])) != start:
            if nxt not in following:
                return v, f, 0  # not a simple loop
            loop.append(nxt)
        ring = v[loop]
        if float(np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum()) >= limit:
            return v, f, 0  # an opening, not a hole
        c = len(v) + len(centres)
        centres.append(ring.mean(axis=0))
        # each boundary edge a->b runs the other way in its cap triangle, as in a closed mesh
        caps += [[b, a, c] for a, b in zip(loop, loop[1:] + loop[:1], strict=True)]
    sv = np.vstack([v, centres])
    sf = np.vstack([f, np.asarray(caps, dtype=np.int32)]).astype(np.int32)
    if not trimesh.Trimesh(sv, sf, process=False).is_watertight:
        return v, f, 0
    return sv, sf, len(centres)


def _read_parts(path: Path, affordance: Affordance) -> list[tuple[str, Affordance, NDArray[np.float64], NDArray[np.int32]]]:
    """The file's parts: (label, affordance, vertices, triangles); several for an OBJ whose group,
    object or material names are all affordances, else one with `affordance`."""
    what = f"mesh file {str(path)!r}"
    if not path.is_file():
        raise ConfigError(f"{what} not found; give the path of a .obj, .stl or .ply file (or an object's .xml or .urdf)")
    if path.suffix.lower() not in ACCEPTED_SUFFIXES:
        raise ConfigError(f"{what}: unsupported extension {path.suffix!r}; accepted: {', '.join(ACCEPTED_SUFFIXES)}")
    if path.suffix.lower() in DESCRIPTION_SUFFIXES:
        return _description_parts(path, affordance)
    suffix = path.suffix.lower()
    labels = _obj_face_labels(path) if suffix == ".obj" else _ply_face_labels(path) if suffix == ".ply" else None
    v, f = _load(path)
    if labels is None:
        return [(_slug(path.stem), affordance, v, f)]
    vertices, faces = labels
    out = []
    for label, tri in faces.items():
        used = np.unique(tri)
        remap = np.full(len(vertices), -1)
        remap[used] = np.arange(len(used))
        pv, pf = _clean(what + f" (part {label!r})", vertices[used], remap[tri])
        out.append((label, Affordance(label), pv, pf))
    return out


_NAMES = {a.value for a in Affordance}


def _description_parts(path: Path, affordance: Affordance) -> list[tuple[str, Affordance, NDArray[np.float64], NDArray[np.int32]]]:
    """The geoms of an MJCF or URDF object as triangles in its first body's frame, one part per
    geom: a geom whose name is (or ends in `_` and) a UMD affordance has that affordance, the rest
    `affordance`. MuJoCo reads the file (meshes relative to it, as it resolves them)."""
    import mujoco
    import trimesh

    what = f"object description {str(path)!r}"
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ConfigError(f"{what} cannot be read by MuJoCo: {' '.join(str(exc).split())[:300]}") from None
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    # its first body and those below it; a URDF's lone fixed link is MuJoCo's worldbody itself
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    root = roots[0] if roots else 0

    def below(b: int) -> bool:
        while b not in (0, root):
            b = int(model.body_parentid[b])
        return b == root
    T_root = np.eye(4)
    T_root[:3, :3], T_root[:3, 3] = data.xmat[root].reshape(3, 3), data.xpos[root]
    out = []
    for g in range(model.ngeom):
        if not below(int(model.geom_bodyid[g])):
            continue
        gtype, size = int(model.geom_type[g]), model.geom_size[g]
        if gtype == mujoco.mjtGeom.mjGEOM_MESH:
            m = int(model.geom_dataid[g])
            v0, nv, f0, nf = model.mesh_vertadr[m], model.mesh_vertnum[m], model.mesh_faceadr[m], model.mesh_facenum[m]
            mesh = trimesh.Trimesh(model.mesh_vert[v0:v0 + nv].astype(float), model.mesh_face[f0:f0 + nf], process=False)
        elif gtype == mujoco.mjtGeom.mjGEOM_BOX:
            mesh = trimesh.creation.box(extents=2 * size[:3])
        elif gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            mesh = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
        elif gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
            mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
        elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
            mesh = trimesh.creation.capsule(radius=size[0], height=2 * size[1], count=[16, 16])
        elif gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
            mesh.apply_scale(size[:3])
        else:
            continue  # planes, height fields: not part of a hand-held object
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
        mesh.apply_transform(np.linalg.inv(T_root) @ T)
        name = model.geom(g).name or f"geom-{g}"
        label = name.lower().rsplit("_", 1)[-1]
        aff = Affordance(label) if label in _NAMES else affordance
        v, f = _clean(what + f" (geom {name!r})", np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64))
        out.append((_slug(name), aff, v, f))
    if not out:
        raise ConfigError(f"{what}: its first body has no box, sphere, cylinder, capsule, ellipsoid or mesh geom")
    return out


def _obj_face_labels(path: Path) -> tuple[NDArray[np.float64], dict[str, NDArray[np.int64]]] | None:
    """An OBJ's vertices and its triangles by label, when the names of its groups, objects or
    materials (the last one given before a face) are UMD affordances; None when none is one."""
    vertices: list[list[float]] = []
    faces: dict[str, list[list[int]]] = {}
    label = None
    try:
        for line in path.read_text(errors="replace").splitlines():
            head, _, rest = line.strip().partition(" ")
            if head == "v":
                vertices.append([float(x) for x in rest.split()[:3]])
            elif head in ("g", "o", "usemtl"):
                label = rest.strip().lower() or None
            elif head == "f" and label is not None:
                idx = [int(t.split("/")[0]) for t in rest.split()]
                idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]
                faces.setdefault(label, []).extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    except ValueError:
        return None  # not a plain OBJ: trimesh reads it, or says what is wrong
    named = [n for n in faces if n in _NAMES]
    if not named:
        return None
    if len(named) < len(faces):
        others = [n for n in faces if n not in _NAMES]
        raise ConfigError(f"mesh file {str(path)!r}: faces labelled {', '.join(map(repr, others))} beside affordance "
                          f"labels; label every face with one of: {', '.join(a.value for a in Affordance)}")
    tris = {n: np.asarray(t, np.int64).reshape(-1, 3) for n, t in faces.items()}
    if any(len(t) and (t.min() < 0 or t.max() >= len(vertices)) for t in tris.values()):
        raise ConfigError(f"mesh file {str(path)!r}: a face names a vertex the file does not have")
    return np.asarray(vertices, float).reshape(-1, 3), tris


PLY_LABEL_PROPERTIES = ("label", "affordance")  # a face property of UMD ids: 1 grasp ... 7 wrap-grasp


def _ply_face_labels(path: Path) -> tuple[NDArray[np.float64], dict[str, NDArray[np.int64]]] | None:
    """A PLY's vertices and its triangles by affordance, when its faces carry a `label` (or
    `affordance`) property of UMD ids (core/affordance.py: 1 grasp, 2 cut, ... 7 wrap-grasp);
    None without one."""
    import trimesh

    what = f"mesh file {str(path)!r}"
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on a broken file
        raise ConfigError(f"{what} cannot be read as .ply: {type(exc).__name__}: {exc}") from None
    data = ((getattr(mesh, "metadata", None) or {}).get("_ply_raw") or {}).get("face", {}).get("data") or {}
    prop = next((k for k in PLY_LABEL_PROPERTIES if k in data), None)
    if prop is None:
        return None
    ids = np.asarray(data[prop]).reshape(-1).astype(np.int64)
    corners = data.get("vertex_indices")
    # trimesh fans an n-gon into n - 2 triangles, in the file's order
    per_face = np.array([len(c) - 2 for c in corners]) if corners is not None and len(corners) == len(ids) else np.ones(len(ids), int)
    labels = np.repeat(ids, np.maximum(per_face, 0))
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if len(labels) != len(faces):
        raise ConfigError(f"{what}: {len(ids)} face labels for {len(faces)} triangles; give a label per face")
    bad = sorted(set(labels.tolist()) - set(range(1, NUM_AFFORDANCE_CLASSES)))
    if bad:
        raise ConfigError(f"{what}: face {prop} values {bad[:5]} are not affordances; accepted: "
                          + ", ".join(f"{i} {UMD_AFFORDANCES[i]}" for i in range(1, NUM_AFFORDANCE_CLASSES)))
    tris = {UMD_AFFORDANCES[i]: faces[labels == i] for i in sorted(set(labels.tolist()))}
    return np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64), tris


def _load(path: Path) -> Piece:
    """Vertices and triangles of the file, duplicates merged and zero-area triangles dropped."""
    import trimesh

    what = f"mesh file {str(path)!r}"
    try:
        # process=False first: trimesh would otherwise drop NaN vertices without a word.
        raw = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on a broken file
        raise ConfigError(f"{what} cannot be read as {path.suffix.lower()}: {type(exc).__name__}: {exc}") from None
    v = np.asarray(getattr(raw, "vertices", np.zeros((0, 3))), dtype=float)
    f = np.asarray(getattr(raw, "faces", np.zeros((0, 3))), dtype=np.int64)
    return _clean(what, v, f)


def _clean(what: str, v: NDArray[np.float64], f: NDArray[np.int64]) -> Piece:
    import trimesh

    if len(v) == 0 or len(f) == 0:
        raise ConfigError(f"{what} holds no triangles (an empty mesh, or only points and lines)")
    if not np.all(np.isfinite(v)):
        raise ConfigError(f"{what} has {int((~np.isfinite(v)).any(axis=1).sum())} vertices that are not finite "
                          "(NaN or inf)")
    mesh = trimesh.Trimesh(v, f, process=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0 or len(mesh.vertices) < 4:
        raise ConfigError(f"{what} is degenerate: no triangle of it has an area")
    # Triangles wound against their neighbours (a scan's flipped faces) turned to match them, and a
    # closed mesh wound inside out turned outward: else its volume (the mass from a density) is
    # wrong and the renderer culls the turned faces.
    trimesh.repair.fix_normals(mesh, multibody=True)
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32)


def _two_sided(vertices: NDArray[np.float64], faces: NDArray[np.int32]) -> Piece:
    """An open mesh gets a back side: MuJoCo draws only the front of a triangle, so a cup's inside
    would otherwise be seen through. The back side has vertices of its own, for its own normals."""
    import trimesh

    if trimesh.Trimesh(vertices, faces, process=False).is_watertight:
        return vertices, faces
    return np.vstack([vertices, vertices]), np.vstack([faces, faces[:, ::-1] + len(vertices)]).astype(np.int32)


def _hull(points: NDArray[np.float64]) -> Piece:
    import trimesh

    with np.errstate(all="ignore"):  # trimesh divides by the volume of a flat sliver
        hull = trimesh.convex.convex_hull(points)  # outward, consistently wound triangles
    return np.asarray(hull.vertices, dtype=float), np.asarray(hull.faces, dtype=np.int32)


def _vhacd(vertices: NDArray[np.float64], faces: NDArray[np.int32], max_pieces: int) -> list[Piece]:
    """Convex pieces of the mesh (V-HACD voxelises it, so open meshes are fine); falls back to one hull."""
    import vhacdx  # type: ignore[import-untyped]

    pieces: list[Piece] = []
    vtk_faces = np.column_stack([np.full(len(faces), 3), faces]).ravel().astype(np.uint32)  # 3, a, b, c, 3, ...
    for points, _ in vhacdx.compute_vhacd(vertices, vtk_faces, maxConvexHulls=max_pieces, resolution=VOXELS):
        try:
            v, f = _hull(np.asarray(points, dtype=float))
        except Exception:  # noqa: S112 - a flat sliver (qhull refuses it): the other pieces cover it
            continue
        if MeshGeometry(v, f).volume_m3 > 1e-12:
            pieces.append((v, f))
    return pieces or [_hull(vertices)]


def _cache_dir() -> Path:
    if os.environ.get("HANDOVERKIT_CACHE_DIR"):
        return Path(os.environ["HANDOVERKIT_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "handoverkit"


def _cached_vhacd(vertices: NDArray[np.float64], faces: NDArray[np.int32], max_pieces: int) -> list[Piece]:
    key = hashlib.sha256(np.ascontiguousarray(vertices, dtype=np.float64).tobytes()
                         + np.ascontiguousarray(faces, dtype=np.int32).tobytes()
                         + f"vhacd {max_pieces} {VOXELS}".encode()).hexdigest()[:32]
    file = _cache_dir() / "mesh-pieces" / f"{key}.npz"
    try:
        with np.load(file) as data:
            n = len(data.files) // 2
            return [(data[f"v{i}"], data[f"f{i}"]) for i in range(n)]
    except (OSError, KeyError, ValueError):
        pass  # not there yet, or unreadable: compute it
    pieces = _vhacd(vertices, faces, max_pieces)
    try:
        file.parent.mkdir(parents=True, exist_ok=True)
        tmp = file.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, **{f"{k}{i}": a for i, (v, f) in enumerate(pieces) for k, a in (("v", v), ("f", f))})
        tmp.replace(file)
    except OSError:
        pass  # a read-only home: the pieces are only not kept
    return pieces


__all__ = ["ACCEPTED_SUFFIXES", "DECOMPOSITIONS", "DESCRIPTION_SUFFIXES", "MESH_SUFFIXES", "UP_AXES", "LoadedMesh", "load_mesh_object", "mesh_object"]
