"""Side views of one soft open-palm episode around its grasp: where the fingers and thumb meet the palm.

    .venv/bin/python scripts/soft_episode_views.py --object marker --seed 1 --out docs/images/soft_marker_failure.png
    .venv/bin/python scripts/soft_episode_views.py --object pink-lego --set approach_tilt_deg=20 --out /tmp/v.png

Runs the episode of scene `open-palm-golf-ball` with `--object` and `--seed` (the same episode as
`handoverkit episode open-palm-golf-ball --object OBJ --seed S --episodes 1`) and renders, from
the side of the giver's hand (a free camera 35 cm from the object, looking across the hand),
`--frames` views every `--every-s` simulated seconds from `--from-s` after the descent began.
Prints the episode's status and phases.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.core.errors import HandoverkitError

TILE = (240, 320)  # rows, columns of one view


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--object", default="marker", help="an object of the catalogue (default marker)")
    ap.add_argument("--seed", type=int, default=0, help="the episode's seed (default 0)")
    ap.add_argument("--effector", default=None, help="a registered soft hand (default: the scene's)")
    ap.add_argument("--policy", default="soft-open-palm", help="soft-open-palm or soft-baseline-pinch")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="a pipeline setting (repeatable)")
    ap.add_argument("--frames", type=int, default=8, help="views (default 8)")
    ap.add_argument("--from-s", type=float, default=1.0, help="first view, seconds after the descent began (default 1)")
    ap.add_argument("--every-s", type=float, default=0.4, help="simulated seconds between views (default 0.4)")
    ap.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = ap.parse_args(argv)
    if args.frames < 1 or args.every_s <= 0:
        print("error: --frames must be at least 1 and --every-s positive", file=sys.stderr)
        return 2
    try:
        return _run(args)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    import mujoco
    import numpy as np
    from PIL import Image, ImageDraw

    from handoverkit.bench.episode import EpisodeSpec, run_episode
    from handoverkit.bench.policies import POLICIES
    from handoverkit.sim.objects import OBJECTS
    from handoverkit.sim.scenes import SCENES

    OBJECTS.get(args.object)  # an unknown name fails here, listing the accepted ones
    entry = POLICIES.get(args.policy)
    overrides = tuple(args.set)
    entry.build(overrides=overrides).close()  # a bad setting fails before the episode runs
    config = replace(SCENES.get("open-palm-golf-ball"), object=args.object)
    if args.effector is not None:
        from handoverkit.sim.effectors import EFFECTORS

        config = replace(config, effector=EFFECTORS.get(args.effector).name)
    views: list[tuple[float, np.ndarray]] = []
    state: dict = {"next": 0.0, "renderer": None}

    def on_step(world) -> None:
        if world.time_s < state["next"]:
            return
        state["next"] += 0.1
        if state["renderer"] is None:
            state["renderer"] = mujoco.Renderer(world.model, *TILE)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = world.data.xpos[world.object_body]
        cam.distance, cam.azimuth, cam.elevation = 0.35, 90.0, -10.0
        state["renderer"].update_scene(world.data, camera=cam)
        views.append((world.time_s, state["renderer"].render().copy()))

    outcome = run_episode(EpisodeSpec(scene_name="open-palm-golf-ball", scene=config, seed=args.seed),
                          lambda: entry.build(overrides=overrides), on_step=on_step)
    print(f"{outcome.status.value}: {outcome.reason}")
    print("phases: " + ", ".join(f"{t:.2f} s {name}" for t, name in outcome.events))
    starts = [t for t, name in outcome.events if name in ("descend", "approach")]
    if not starts:
        print("error: the episode ended before its descent; no views to show", file=sys.stderr)
        return 1
    wanted = [starts[0] + args.from_s + k * args.every_s for k in range(args.frames)]
    picked = [min(views, key=lambda v: abs(v[0] - t)) for t in wanted if t <= views[-1][0] + 0.05]
    cols = min(4, len(picked))
    rows = -(-len(picked) // cols)
    sheet = Image.new("RGB", (cols * TILE[1], rows * TILE[0]))
    for k, (t, rgb) in enumerate(picked):
        tile = Image.fromarray(rgb)
        ImageDraw.Draw(tile).text((6, 6), f"{t:.1f} s", fill=(255, 255, 0))
        sheet.paste(tile, ((k % cols) * TILE[1], (k // cols) * TILE[0]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(args.out, optimize=True)
    print(f"wrote {args.out} ({len(picked)} views)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
