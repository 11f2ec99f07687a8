"""Objects from a user's own mesh file (.obj or .stl, watertight or not, in any unit).

`mesh_object(path, ...)` loads the mesh (trimesh), optionally scales it so that its longest side is
`size_m`, centres its bounding box on the object frame and returns an `ObjectModel` of two kinds of
"mesh" part: the original triangles, which are seen (and cast the depth readings) but do not
collide, and a convex decomposition of them (V-HACD, through vhacdx), hidden, which collides and
carries the mass. MuJoCo collides every mesh as its convex hull, so a concave shape such as a cup
needs the pieces: its hull alone would be a closed solid. The mesh keeps its own axes: as with the
built-in objects, an open vessel stands with its opening at +z and a long tool lies along x.

Register the result to use it in any scene (`compose(scene, object=name)`, `--object name`):

    OBJECTS.add("my-mug", mesh_object("mug.obj", name="my-mug", size_m=0.12, mass_kg=0.3))

The decomposition takes seconds for a mesh of some thousand triangles; it is cached on disk, keyed
by the scaled mesh and the settings, under $HANDOVERKIT_CACHE_DIR (default ~/.cache/handoverkit).
"""
from __future__ import annotations

import hashlib
import math
import os
import re
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.sim.objects import RGBA, Affordance, MeshGeometry, ObjectModel, ObjectPart

ACCEPTED_SUFFIXES = (".obj", ".stl")
DECOMPOSITIONS = ("vhacd", "hull")  # convex pieces (V-HACD), or the mesh's one convex hull (convex shapes)
# Without size_m the mesh's units are taken as metres; a longest side outside this range is no
# hand-held object and almost surely another unit (a mesh in millimetres, say).
SIDE_RANGE_M = (0.005, 1.5)
VOXELS = 100_000  # V-HACD's voxel resolution: about 2 mm voxels on a 10 cm object

Piece = tuple[NDArray[np.float64], NDArray[np.int32]]


def mesh_object(path: str | os.PathLike[str], *, name: str | None = None, size_m: float | None = None,
                mass_kg: float = 0.1, affordance: Affordance = Affordance.GRASP,
                rgba: RGBA = (0.7, 0.7, 0.72, 1.0), category: str = "mesh", dark_or_shiny: bool = False,
                decomposition: str = "vhacd", max_pieces: int = 16, cache: bool = True) -> ObjectModel:
    """An object from the mesh file at `path`; raises ConfigError naming the file for bad input.

    name: the object's name (default: the file's stem, lower case, with dashes); size_m: scale the
    mesh so its longest side is this (default: its units are metres); affordance: the UMD label of
    every part; decomposition: "vhacd" (up to max_pieces convex pieces) or "hull" (one convex hull,
    for convex shapes); cache: keep the pieces on disk for the next call with the same mesh.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"mesh file {str(path)!r} not found; give the path of a .obj or .stl file")
    suffix = path.suffix.lower()
    if suffix not in ACCEPTED_SUFFIXES:
        raise ConfigError(f"mesh file {str(path)!r}: unsupported extension {path.suffix!r}; "
                          f"accepted: {', '.join(ACCEPTED_SUFFIXES)}")
    if size_m is not None and not (math.isfinite(size_m) and size_m > 0):
        raise ConfigError(f"mesh file {str(path)!r}: size_m must be a positive length in metres, got {size_m!r}")
    if not (math.isfinite(mass_kg) and mass_kg > 0):
        raise ConfigError(f"mesh file {str(path)!r}: mass_kg must be positive, got {mass_kg!r}")
    if decomposition not in DECOMPOSITIONS:
        raise ConfigError(f"mesh file {str(path)!r}: decomposition {decomposition!r}; "
                          f"accepted: {', '.join(DECOMPOSITIONS)}")
    if max_pieces < 1:
        raise ConfigError(f"mesh file {str(path)!r}: max_pieces must be at least 1, got {max_pieces}")
    vertices, faces = _load(path)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    extent = hi - lo
    if extent.min() <= 1e-6 * extent.max():
        raise ConfigError(f"mesh file {str(path)!r} is degenerate: its vertices lie in one plane or line "
                          f"(extents {extent.tolist()}); an object needs a mesh with thickness")
    if size_m is not None:
        scale = size_m / float(extent.max())
    elif SIDE_RANGE_M[0] <= extent.max() <= SIDE_RANGE_M[1]:
        scale = 1.0
    else:
        raise ConfigError(f"mesh file {str(path)!r} is {extent.max():g} units long, which as metres is no "
                          "hand-held object; pass size_m= (its longest side in metres) to scale it")
    vertices = (vertices - (lo + hi) / 2) * scale
    if decomposition == "hull":
        pieces = [_hull(vertices)]
    else:
        pieces = _cached_vhacd(vertices, faces, max_pieces) if cache else _vhacd(vertices, faces, max_pieces)
    name = name or re.sub(r"[^a-z0-9]+", "-", path.stem.lower()).strip("-") or "mesh"
    parts = [ObjectPart(name="visual", geom_type="mesh", mesh=MeshGeometry(*_two_sided(vertices, faces)),
                        collides=False, affordance=affordance)]
    parts += [ObjectPart(name=f"piece-{i}", geom_type="mesh", mesh=MeshGeometry(v, f), visible=False,
                         affordance=affordance) for i, (v, f) in enumerate(pieces)]
    return ObjectModel(name=name, category=category, source="mesh file", parts=tuple(parts), mass_kg=mass_kg,
                       rgba=rgba, dark_or_shiny=dark_or_shiny)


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


__all__ = ["ACCEPTED_SUFFIXES", "DECOMPOSITIONS", "mesh_object"]
