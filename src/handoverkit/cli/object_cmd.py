"""`handoverkit object add MESH --out OBJECT.json` (a user's mesh as an object file a scene can
name: `--object OBJECT.json`) and `handoverkit object show OBJECT.json` (its size, mass, parts and
a check of its mesh)."""
from __future__ import annotations

import argparse
from pathlib import Path

from handoverkit.core.errors import ConfigError

# The keywords of sim.mesh_objects' messages and the flags that set them here.
_FLAGS = {"size_m=": "--size-m", "scale=": "--scale", "size_m (": "--size-m (", "scale (": "--scale (",
          "mass_kg or density_kg_m3": "--mass-kg or --density", "up axis": "--up-axis", "rgba must": "--rgba must"}


def add_object_parser(sub) -> None:
    from handoverkit.sim.mesh_objects import UP_AXES
    from handoverkit.sim.objects import Affordance

    grp = sub.add_parser("object", help="a mesh of your own as an object file scenes can name (--object OBJECT.json)")
    cmds = grp.add_subparsers(dest="object_cmd", required=True)
    affs = ", ".join(a.value for a in Affordance)
    p = cmds.add_parser("add", help="write an object file for a mesh (.obj, .stl, .ply), or for part files with their affordances")
    p.add_argument("mesh", nargs="?", metavar="FILE", help="the mesh file (.obj, .stl or .ply; an OBJ whose groups are named "
                                                           "after affordances, or a PLY whose faces carry a 'label' "
                                                           "of UMD ids 1-7, gives one part per affordance)")
    p.add_argument("--out", required=True, metavar="OBJECT.json", help="the object file to write")
    p.add_argument("--name", help="the object's name (default: the mesh file's stem)")
    p.add_argument("--up-axis", default="+z", help=f"the mesh's axis that points up ({', '.join(UP_AXES)}; default +z)")
    p.add_argument("--rotation-deg", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help="a further turn about x, y, z (degrees, after the up axis)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--size-m", type=float, help="scale the mesh so its longest side is this (metres)")
    size.add_argument("--scale", type=float, help="scale the mesh by this factor (0.001 for millimetres)")
    mass = p.add_mutually_exclusive_group()
    mass.add_argument("--mass-kg", type=float, help="the object's mass (default 0.1 kg)")
    mass.add_argument("--density", type=float, metavar="KG_M3",
                      help="its mass from this density and the mesh's volume (its convex hull's if not watertight)")
    p.add_argument("--grip-point-m", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help="where the giver holds it, in the object frame (after turn, scale and centring; default: "
                        "its -x end)")
    p.add_argument("--affordance", default="grasp", help=f"the UMD affordance of FILE ({affs}; default grasp)")
    p.add_argument("--part", action="append", default=[], metavar="FILE=AFFORDANCE",
                   help="a part file and its affordance (repeatable; part files share one frame), e.g. "
                        "--part handle.obj=grasp --part head.obj=pound")
    p.add_argument("--category", help="a UMD category (hammer, mug, ...) for the robot-to-human rules (default mesh)")
    p.add_argument("--rgba", type=float, nargs=4, metavar=("R", "G", "B", "A"),
                   help="its colour, each in [0, 1] (default grey: 0.7 0.7 0.72 1), e.g. --rgba 0.95 0.8 0.2 1")
    p.set_defaults(func=cmd_object_add)
    p = cmds.add_parser("show", help="an object file's size, mass, parts and a check of its mesh")
    p.add_argument("file", metavar="OBJECT.json")
    p.set_defaults(func=cmd_object_show)


def _parts(args: argparse.Namespace) -> list[tuple[str, str]]:
    parts = []
    for spec in args.part:
        file, sep, aff = spec.rpartition("=")
        if not sep or not file or not aff:
            raise ConfigError(f"--part {spec!r}: give FILE=AFFORDANCE, e.g. --part handle.obj=grasp")
        parts.append((file, aff))
    if parts and args.mesh:
        parts.insert(0, (args.mesh, args.affordance))
    if not parts and not args.mesh:
        raise ConfigError("object add needs a mesh FILE or --part FILE=AFFORDANCE (repeatable)")
    return parts


def _with_flags(exc: ConfigError) -> ConfigError:
    text = str(exc)
    for key, flag in _FLAGS.items():
        text = text.replace(key, flag)
    return ConfigError(text)


def cmd_object_add(args: argparse.Namespace) -> int:
    from handoverkit.sim.mesh_objects import load_mesh_object
    from handoverkit.sim.object_files import object_file_doc, read_object_file, write_object_file

    if not args.out.lower().endswith(".json"):
        raise ConfigError(f"--out {args.out!r}: an object file ends in .json (scenes take --object OBJECT.json)")
    parts = _parts(args)
    settings = {"name": args.name, "up_axis": args.up_axis, "rotation_deg": args.rotation_deg, "size_m": args.size_m,
                "scale": args.scale, "mass_kg": args.mass_kg, "density_kg_m3": args.density,
                "grip_point_m": args.grip_point_m, "category": args.category, "rgba": args.rgba,
                "affordance": None if parts else args.affordance}
    doc = object_file_doc(args.out, mesh=None if parts else args.mesh, parts=parts, **settings)
    try:
        loaded = load_mesh_object(args.mesh if not parts else None, parts=parts,
                                  **{k: v for k, v in settings.items() if v is not None})
    except ConfigError as exc:
        raise _with_flags(exc) from None
    from handoverkit.sim.objects import OBJECTS

    if loaded.model.name in OBJECTS:  # scenes could not take it: say so now, not when a scene names it
        raise ConfigError(f"{args.mesh or parts[0][0]}: its object would be named {loaded.model.name!r}, the name of a "
                          "built-in object; give another with --name")
    doc.setdefault("name", loaded.model.name)
    out = write_object_file(args.out, doc)
    read_object_file(out)  # what was written reads back
    _print(loaded, out)
    print(f"use it: handoverkit scene render pinch-banana --object {out}")
    return 0


def cmd_object_show(args: argparse.Namespace) -> int:
    from handoverkit.sim.object_files import load_object_file

    _print(load_object_file(args.file), Path(args.file))
    return 0


def _print(loaded, path: Path) -> None:
    o = loaded.model
    size = " x ".join(f"{100 * v:.1f}" for v in o.size_m)
    print(f"{path}: {o.name} ({o.category}), {size} cm, {1000 * o.mass_kg:.1f} g")
    by_aff: dict[str, list[str]] = {}
    for p in o.parts:
        if p.visible:
            by_aff.setdefault(p.affordance.value, []).append(p.name.removesuffix("visual").rstrip("-") or o.name)
    print("parts: " + "; ".join(f"{a}: {', '.join(names)}" for a, names in by_aff.items()))
    if o.grip_point_m is not None:
        print("grip point: (" + ", ".join(f"{v:.3f}" for v in o.grip_point_m) + ") m")
    closed = "watertight" if loaded.watertight else "not watertight (works: drawn from both sides)"
    print(f"check: {closed}; {loaded.pieces} convex pieces collide; volume {1e6 * loaded.volume_m3:.1f} cm3")
    for note in loaded.notes:
        print(f"note: {note}")


__all__ = ["add_object_parser"]
