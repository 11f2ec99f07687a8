"""Object files: a user's mesh object as a small JSON file a scene can name (`--object OBJECT.json`).

    {"format": "handoverkit-object/1", "name": "my-mug", "mesh": "mug.obj", "up_axis": "+y",
     "size_m": 0.12, "density_kg_m3": 600}

or, per-part affordances from part files, `"parts": [{"mesh": "handle.obj", "affordance": "grasp"},
{"mesh": "head.obj", "affordance": "pound"}]` in place of "mesh". Mesh paths are relative to the
object file's folder; every other key is a setting of `sim.mesh_objects.load_mesh_object`
(`SETTINGS`). `handoverkit object add` writes one; `register_object_file` loads one into `OBJECTS`
under its name (once per process; `plugins.load_plugins` does it for a .json path, so that spawned
workers register the same).
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from handoverkit.core.errors import ConfigError
from handoverkit.sim.mesh_objects import LoadedMesh, load_mesh_object
from handoverkit.sim.objects import OBJECTS

FORMAT = "handoverkit-object/1"
# key -> what it takes (for the messages); None values are left out of a written file
SETTINGS = {"name": "a name", "up_axis": "an axis", "rotation_deg": "3 angles", "size_m": "a length",
            "scale": "a factor", "mass_kg": "a mass", "density_kg_m3": "a density", "grip_point_m": "3 numbers",
            "affordance": "a UMD affordance", "category": "a category", "rgba": "4 numbers in [0, 1]",
            "dark_or_shiny": "true or false", "decomposition": "vhacd or hull", "max_pieces": "a count"}
_NUMBERS = {"size_m", "scale", "mass_kg", "density_kg_m3"}
_VECTORS = {"rotation_deg": 3, "grip_point_m": 3, "rgba": 4}
_STRINGS = {"name", "up_axis", "affordance", "category", "decomposition"}

_REGISTERED: dict[str, str] = {}  # resolved object file -> the name it is registered under


def is_object_file(value: str) -> bool:
    """Whether an --object value names an object file rather than a registered object."""
    return value.lower().endswith(".json")


def object_file_doc(out: str | os.PathLike[str], *, mesh: str | os.PathLike[str] | None = None,
                    parts: list[tuple[str, str]] | tuple = (), **settings: Any) -> dict[str, Any]:
    """The JSON document of an object file to be written at `out`: mesh paths relative to its folder."""
    folder = Path(out).resolve().parent

    def rel(p: str | os.PathLike[str]) -> str:
        return Path(os.path.relpath(Path(p).resolve(), folder)).as_posix()

    doc: dict[str, Any] = {"format": FORMAT}
    if mesh is not None:
        doc["mesh"] = rel(mesh)
    if parts:
        doc["parts"] = [{"mesh": rel(f), "affordance": str(a)} for f, a in parts]
    unknown = sorted(set(settings) - set(SETTINGS))
    if unknown:
        raise ConfigError(f"object file settings {unknown}; accepted: {', '.join(SETTINGS)}")
    doc.update({k: list(v) if isinstance(v, tuple) else v for k, v in settings.items() if v is not None})
    return doc


def write_object_file(out: str | os.PathLike[str], doc: dict[str, Any]) -> Path:
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return path


def read_object_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The settings of `load_mesh_object` the file holds, mesh paths made absolute; one ConfigError
    naming the file and the key for anything wrong."""
    path = Path(path)
    what = f"object file {str(path)!r}"
    if not path.is_file():
        raise ConfigError(f"{what} not found; write one with `handoverkit object add MESH --out {path.name}`")
    try:
        doc = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{what} is not JSON: {exc}") from None
    if not isinstance(doc, dict):
        raise ConfigError(f"{what} must hold a JSON object, got {type(doc).__name__}")
    if doc.get("format") != FORMAT:
        raise ConfigError(f"{what}: format {doc.get('format')!r}; accepted: {FORMAT!r}")
    unknown = sorted(set(doc) - set(SETTINGS) - {"format", "mesh", "parts"})
    if unknown:
        raise ConfigError(f"{what}: unknown keys {unknown}; accepted: format, mesh, parts, {', '.join(SETTINGS)}")
    folder = path.resolve().parent
    out: dict[str, Any] = {}
    if ("mesh" in doc) == ("parts" in doc):
        raise ConfigError(f"{what} needs one of 'mesh' (a mesh file) or 'parts' (a list of {{mesh, affordance}})")
    if "mesh" in doc:
        if not isinstance(doc["mesh"], str) or not doc["mesh"]:
            raise ConfigError(f"{what}: 'mesh' must be a file path relative to the object file, got {doc['mesh']!r}")
        out["path"] = str(folder / doc["mesh"])
    else:
        parts = doc["parts"]
        if (not isinstance(parts, list) or not parts
                or not all(isinstance(p, dict) and set(p) == {"mesh", "affordance"} for p in parts)):
            raise ConfigError(f"{what}: 'parts' must be a non-empty list of {{\"mesh\": FILE, \"affordance\": NAME}}")
        out["parts"] = [(str(folder / p["mesh"]), p["affordance"]) for p in parts]
    for key in set(doc) & set(SETTINGS):
        value = doc[key]
        ok = (isinstance(value, int | float) and not isinstance(value, bool) if key in _NUMBERS
              else isinstance(value, list) and len(value) == _VECTORS[key]
              and all(isinstance(x, int | float) and not isinstance(x, bool) for x in value) if key in _VECTORS
              else isinstance(value, str) if key in _STRINGS
              else isinstance(value, bool) if key == "dark_or_shiny"
              else isinstance(value, int) and not isinstance(value, bool))
        if not ok:
            raise ConfigError(f"{what}: {key!r} must be {SETTINGS[key]}, got {value!r}")
        out[key] = tuple(value) if key in _VECTORS else value
    return out


def load_object_file(path: str | os.PathLike[str]) -> LoadedMesh:
    """The object an object file describes (its name: the file's "name", else its mesh's stem); a
    bad mesh or setting is one ConfigError naming the object file too."""
    settings = read_object_file(path)
    try:
        return load_mesh_object(**settings)
    except ConfigError as exc:
        raise ConfigError(f"object file {str(path)!r}: {exc}") from None


def register_object_file(path: str | os.PathLike[str]) -> str:
    """Registers the file's object in `OBJECTS` (once per process) and returns its name."""
    key = str(Path(path).expanduser().resolve())
    if key in _REGISTERED:
        return _REGISTERED[key]
    model = load_object_file(key).model
    if model.name in OBJECTS:
        raise ConfigError(f"object file {str(path)!r}: an object named {model.name!r} is registered already; give the "
                          "file another \"name\"")
    OBJECTS.add(model.name, model)
    _REGISTERED[key] = model.name
    return model.name


__all__ = ["FORMAT", "SETTINGS", "is_object_file", "load_object_file", "object_file_doc", "read_object_file",
           "register_object_file", "write_object_file"]
