"""`handoverkit dataset dexterous --objects N --views M --out DIR`: the dexterous seed's grasp data set
(docs/dexterous_data.md), resumable, in parallel on local processes or Ray.

Errors are one line on stderr, `handoverkit: error: ...`, exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse

from handoverkit.cli.messages import fail as _fail
from handoverkit.core.errors import HandoverkitError


def _depths(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise HandoverkitError(f"--depths takes comma-separated metres such as 0,0.01,0.02, got {text!r}") from None


def cmd_dataset_dexterous(args: argparse.Namespace) -> int:
    from handoverkit.learning.dex_data.annotate import AnnotationConfig
    from handoverkit.learning.dex_data.generate import DexDataConfig, generate
    from handoverkit.learning.dex_data.taxonomy import taxonomy

    try:
        if not 1 <= args.jobs <= 64:
            return _fail(f"--jobs must be in [1, 64], got {args.jobs}")
        taxes = (tuple(taxonomy(n.strip()).name for n in args.taxonomies.split(",")) if args.taxonomies
                 else AnnotationConfig().taxonomies)
        ann = AnnotationConfig(points=args.points, depths_m=_depths(args.depths), rotations=args.rotations,
                               seed=args.seed, taxonomies=taxes)
        cfg = DexDataConfig(objects=args.objects, views=args.views, split=args.split, seed=args.seed, annotation=ann)
        m = generate(args.out, cfg, jobs=args.jobs, backend=args.backend, address=args.address,
                     progress=not args.quiet)
        if args.export_ahg:
            from handoverkit.learning.dex_data.export import export_ahg, parse_range

            objects = parse_range(args.export_objects) if args.export_objects else None
            e = export_ahg(args.out, args.export_ahg, objects=objects, seed=args.seed, progress=not args.quiet)
            print(f"{args.export_ahg}: {e['count']} handoverkit-dex/1 samples (camera frame) from "
                  f"{len(e['objects'])} objects")
    except HandoverkitError as exc:
        return _fail(str(exc))
    print(f"{m['objects_done']} objects in {args.out}: {m['attempts']} attempts, {m['successes']} successful grasps, "
          f"{m['clouds']} partial clouds, {m['registered']} registered (point, taxonomy) annotations; "
          f"{m['core_seconds']:.0f} core-s, {m['successes_per_core_hour']:.0f} grasps and "
          f"{m['registered_per_core_hour']:.0f} registered annotations per core-hour")
    return 0


def add_dexterous_dataset_parser(dataset_subparsers: argparse._SubParsersAction) -> None:
    """Add `dexterous` to the subcommands of `handoverkit dataset`."""
    from handoverkit.bench.batch import BACKENDS
    from handoverkit.learning.dex_data.annotate import DEPTHS_M, POINTS, ROTATIONS
    from handoverkit.learning.dex_data.taxonomy import TAXONOMY_NAMES

    p = dataset_subparsers.add_parser("dexterous", help="dexterous-hand grasp annotations on procedural objects, "
                                      "hold-tested, registered to partial views (resumable)")
    p.add_argument("--objects", type=int, required=True, help="objects (train: up to 100000, novel: up to 15)")
    p.add_argument("--views", type=int, default=4, help="random-pose scenes per object, 4 cameras each (default 4)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder of the shards and manifest.json")
    p.add_argument("--split", default="train", choices=("train", "novel"), help="training or novel objects")
    p.add_argument("--jobs", type=int, default=1, help="objects in parallel (default 1)")
    p.add_argument("--backend", default="local", choices=BACKENDS, help="local processes or Ray (default local)")
    p.add_argument("--address", default=None, help="a running Ray cluster's HOST:PORT (with --backend ray)")
    p.add_argument("--seed", type=int, default=0, help="seed of the objects, points and poses (default 0)")
    p.add_argument("--points", type=int, default=POINTS, help=f"surface points per object (default {POINTS})")
    p.add_argument("--depths", default=",".join(str(d) for d in DEPTHS_M), help="approach depths in m, comma-separated")
    p.add_argument("--rotations", type=int, default=ROTATIONS, help=f"in-plane rotations (default {ROTATIONS})")
    p.add_argument("--taxonomies", default="", help=f"comma-separated subset of {', '.join(TAXONOMY_NAMES)} (default all)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--export-ahg", metavar="OUT", help="then write AHG-Net's handoverkit-dex/1 samples (camera frame) to OUT")
    p.add_argument("--export-objects", metavar="RANGE", help="objects to export, START:STOP or a,b,c (default all)")
    p.set_defaults(func=cmd_dataset_dexterous)


__all__ = ["add_dexterous_dataset_parser", "cmd_dataset_dexterous"]
