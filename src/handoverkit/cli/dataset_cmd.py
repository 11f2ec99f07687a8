"""`handoverkit dataset hanet --site SITE --out DIR`: the HANet data set's federated client sites and
test sets (seed 001, Table II), generated in the simulator with labels from its geometry
(docs/hanet_data.md). Resumable: complete shards in DIR are kept and generation continues.

Errors are one line on stderr, `handoverkit: error: ...`, exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse

from handoverkit.cli.messages import fail as _fail
from handoverkit.core.errors import HandoverkitError


def cmd_dataset_hanet(args: argparse.Namespace) -> int:
    from handoverkit.learning.hanet_data import HanetDataConfig, generate_site, label_stats, parse_size

    try:
        cfg = HanetDataConfig(site=args.site, images=args.images, seed=args.seed, size_px=parse_size(args.size_px),
                              shard_size=args.shard_size)
        if not 1 <= args.jobs <= 64:
            return _fail(f"--jobs must be in [1, 64], got {args.jobs}")
        manifest = generate_site(args.out, cfg, jobs=args.jobs, progress=not args.quiet)
        stats = label_stats(args.out)
    except HandoverkitError as exc:
        return _fail(str(exc))
    minutes = max(manifest["seconds"], 1e-6) / 60
    print(f"{cfg.site}: {manifest['count']} images ({manifest['size_px'][1]}x{manifest['size_px'][0]}) in {args.out}, "
          f"{manifest['seconds']:.0f} s in all ({manifest['count'] / minutes:.1f} images/min); good-grasp pixels per "
          f"theta {stats['good_pixels']}, grasp regions {stats['grasp_regions_total']}, images with a good grasp "
          f"{stats['images_with_good_grasp']}")
    return 0


def add_dataset_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add `dataset hanet` to a command line's subcommands."""
    from handoverkit.learning.hanet_sites import SITES

    dataset = subparsers.add_parser("dataset", help="generate training and test data sets in the simulator")
    sub = dataset.add_subparsers(dest="dataset_cmd", required=True)
    from handoverkit.cli.dex_dataset_cmd import add_dexterous_dataset_parser

    add_dexterous_dataset_parser(sub)
    p = sub.add_parser("hanet", help="HANet grasp-affordance data: a federated client site or a test set (resumable)")
    p.add_argument("--site", required=True, metavar="SITE",
                   help="; ".join(f"{s.name}: {s.description}" for s in SITES.values()).replace("%", "%%"))
    p.add_argument("--out", required=True, metavar="DIR", help="the site's folder (shards and manifest.json)")
    p.add_argument("--images", type=int, default=400, help="images in the site (default 400)")
    p.add_argument("--seed", type=int, default=0, help="seed of the whole site (default 0)")
    p.add_argument("--jobs", type=int, default=1, help="processes generating shards in parallel (default 1)")
    p.add_argument("--size-px", default="160x120", metavar="WxH",
                   help="stored image size, 4:3, from 32x24 to 640x480 (default 160x120)")
    p.add_argument("--shard-size", type=int, default=50, help="images per shard file (default 50)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=cmd_dataset_hanet)


__all__ = ["add_dataset_parser", "cmd_dataset_hanet"]
