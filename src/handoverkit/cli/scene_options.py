"""The scene options that `scene render`, `perceive`, `episode`, `demo`, `bench` and `experiment`
share, added and read in this one place.

`add_scene_options(parser, ...)` adds those of them a command has (the scene, its parts by name,
the camera, the recorded giver, `--plugin`) and remembers which, so that a message names only
flags the command has; `scene_from(args)` turns the parsed flags into a checked `SceneConfig`
(`sim.scenes.compose`), `part_swaps(args)` gives the swapped parts for a command that applies
them to scenes of its own (`bench`'s suite). `--plugin` is read before the parser is built (what
a plugin registers is in the help); here it is only listed in each command's help.
"""
from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from handoverkit.core.errors import ConfigError, UnknownNameError

if TYPE_CHECKING:
    from handoverkit.core.giver_motion import GiverMotion
    from handoverkit.sim.config import SceneConfig

PLUGIN_HELP = ("import a module (dotted name or .py file, repeatable) for the objects, scenes and pipelines it "
               "registers; installed packages can also declare handoverkit.plugins entry points")
GIVER_HELP = "the giver follows a person's recorded hand motion (`handoverkit giver from-video`)"
SCENE_HELP = "a registered scene (see `handoverkit scene list`)"
SET_HELP = "override a field of the policy's config (repeatable), e.g. --set force_threshold_n=4"


def _part_help() -> dict[str, str]:
    """Each part's help, naming the registered choices (plugins are loaded before the parser is built)."""
    from handoverkit.sim.arms import ARMS
    from handoverkit.sim.config import HoldType, Presentation
    from handoverkit.sim.effectors import EFFECTORS

    return {"arm": f"swap the arm ({', '.join(ARMS.names())})",
            "effector": f"swap the end-effector ({', '.join(EFFECTORS.names())})",
            "object": "swap the object: a registered one (see `handoverkit scene list`, or one a --plugin registers) "
                      "or an object file OBJECT.json (`handoverkit object add`)",
            "hold": f"swap the giver's hold ({', '.join(h.value for h in HoldType)})",
            "presentation": f"where the giver offers ({', '.join(p.value for p in Presentation)})"}


def add_scene_options(p: argparse.ArgumentParser, *, scene: str | None = "one", scene_default: str | None = None,
                      parts: Sequence[str] | None = None, camera: str | None = None,
                      giver: bool = True, settings: str | None = None, helps: Mapping[str, str] | None = None) -> None:
    """Adds the shared scene options a command has. `scene`: "one" (a positional SCENE), "many"
    (positional SCENE...), "option" (`--scene NAME`, default `scene_default`) or None (no scene);
    `parts`: the parts it swaps (default every one of `sim.scenes.SCENE_PARTS`); `camera`: the
    default of `--camera` (a camera of the scene, or "all" where the command takes every
    one; None: no --camera; "": --camera without a default); `giver`: whether it takes `--giver GIVER.json`; `settings`: `--set` for one
    policy ("policy": FIELD=VALUE) or for several pipelines ("pipelines": [PIPELINE:]FIELD=VALUE,
    routed by `bench.benchmark.route_settings`), None: no --set; `helps`: a help text of the
    command's own for a part, "camera", "giver" or "set". Every command gets `--plugin` in its help."""
    from handoverkit.sim.scenes import SCENE_PARTS

    flags = []
    if scene == "many":
        p.add_argument("scenes", nargs="+", metavar="scene", help="registered scenes (see `handoverkit scene list`)")
    elif scene == "one":
        p.add_argument("scene", help=SCENE_HELP)
    elif scene == "option":
        p.add_argument("--scene", default=scene_default,
                       help=SCENE_HELP + (f" (default {scene_default})" if scene_default else ""))
        flags.append("--scene")
    g = p.add_argument_group("shared options (the same flags in scene render, perceive, episode, demo, bench and "
                             "experiment)")
    texts = {**_part_help(), **(helps or {})}
    for part in SCENE_PARTS if parts is None else parts:
        if part not in SCENE_PARTS:
            raise ValueError(f"unknown scene part {part!r}; accepted: {', '.join(SCENE_PARTS)}")
        g.add_argument(f"--{part}", metavar="NAME", help=texts[part])
        flags.append(f"--{part}")
    if camera is not None:
        g.add_argument("--camera", default=camera or None,
                       help=texts.get("camera") or f"a camera of the scene (default {camera}; `handoverkit scene list` names them)")
        flags.append("--camera")
    if giver:
        g.add_argument("--giver", metavar="GIVER.json", help=texts.get("giver", GIVER_HELP))
        flags.append("--giver")
    if settings is not None:
        metavar = {"policy": "FIELD=VALUE", "pipelines": "[PIPELINE:]FIELD=VALUE"}[settings]
        g.add_argument("--set", action="append", default=[], metavar=metavar, help=texts.get("set", SET_HELP))
        flags.append("--set")
    # read before parsing (cli/main.py); SUPPRESS keeps a value given before the command
    g.add_argument("--plugin", action="append", default=argparse.SUPPRESS, metavar="MODULE", help=PLUGIN_HELP)
    p.set_defaults(scene_flags=tuple(flags), scene_camera_all=camera == "all")


def has_flag(args: argparse.Namespace, flag: str) -> bool:
    """Whether the command that parsed `args` has the shared scene option `flag` (e.g. "--effector")."""
    return flag in getattr(args, "scene_flags", ())


def part_swaps(args: argparse.Namespace) -> dict[str, str]:
    """The parts swapped on the command line, {part: name}, in `SCENE_PARTS` order; an object file
    (`--object OBJECT.json`) is registered (in spawned workers too) and named by its object's name."""
    from handoverkit.sim.scenes import SCENE_PARTS

    swaps = {k: getattr(args, k) for k in SCENE_PARTS if has_flag(args, f"--{k}") and getattr(args, k)}
    if "object" in swaps:
        swaps["object"] = object_name(swaps["object"])
    return swaps


def object_name(value: str) -> str:
    """The registered object an --object value names: the value, or an object file's object."""
    from handoverkit.sim.object_files import is_object_file, register_object_file

    if not is_object_file(value):
        return value
    from handoverkit.plugins import load_plugins

    load_plugins([value])  # listed with the plugins: spawned workers register it too
    return register_object_file(value)


def giver_motion(args: argparse.Namespace) -> GiverMotion | None:
    """The recorded giver motion that --giver names, or None."""
    if not getattr(args, "giver", None):
        return None
    from handoverkit.core.giver_motion import load_giver_motion

    return load_giver_motion(args.giver)


def scene_from(args: argparse.Namespace, name: str | None = None) -> SceneConfig:
    """The scene the options name (`name` in place of the parsed scene), its parts swapped and its
    camera (if the command takes one) checked: every name fails here, with the accepted ones."""
    from handoverkit.sim.scenes import compose

    base = name or args.scene
    config = compose(base, **part_swaps(args), giver_motion=giver_motion(args))
    camera = args.camera if has_flag(args, "--camera") else None
    takes_all = getattr(args, "scene_camera_all", False)
    if camera is not None and not (takes_all and camera == "all"):
        names = [c.name for c in config.cameras]
        if camera not in names:
            raise UnknownNameError("camera", camera, names + (["all"] if takes_all else []))
    return config


def scene_stem(args: argparse.Namespace, name: str | None = None) -> str:
    """The scene's name with every swapped part, for output files: renders of one scene with other
    parts never overwrite each other."""
    return "-".join([name or args.scene, *part_swaps(args).values()])


def check_effector(args: argparse.Namespace, policy: str, config: SceneConfig, scene: str) -> None:
    """Refuses a policy made for another kind of end-effector than the scene's, naming the ones
    that fit, and --effector where the command has it."""
    from handoverkit.bench.policies import effector_mismatch

    why = effector_mismatch(policy, config.effector, f"scene {scene!r}")
    if why is not None:
        raise ConfigError(why + (" (swap it with --effector NAME)" if has_flag(args, "--effector") else ""))


__all__ = ["GIVER_HELP", "PLUGIN_HELP", "add_scene_options", "check_effector", "giver_motion", "has_flag", "object_name", "part_swaps",
           "scene_from", "scene_stem"]
