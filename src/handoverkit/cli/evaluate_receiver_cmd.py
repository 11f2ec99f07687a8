"""`handoverkit evaluate receiver BAG... [--labels-topic /leg_cluster_positions] [--pictures DIR]`: the
receiver estimate against labelled legs, per bag and in all.

The labelled person of a scan is the midpoint of two labelled legs within 0.5 m of each other, else
the labelled leg nearest the scanner (the leg_tracker project's bags label every leg of the person
in view). Only scans whose person lies in the estimator's window count ("in window"); a hit is an
estimate within `--tolerance` (0.2 m) of the person. Prints, per bag: scans, scans in window, the
share of hits, the share without an estimate, the median error of the estimates. Writes a picture
per scan (every `--every`-th) into `--pictures`.
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from handoverkit.cli.messages import fail
from handoverkit.core.errors import HandoverkitError

__all__ = ["add_parser", "cmd_evaluate_receiver", "summary_line"]


def summary_line(name: str, n: int, errors: list[float], tolerance_m: float = 0.2) -> str:
    """One row: scans, scans in window, hits, no estimate, median error of the estimates."""
    e = np.asarray(errors, dtype=float)
    k = len(e)
    hit = float(np.mean(e < tolerance_m)) if k else float("nan")
    none = float(np.mean(np.isinf(e))) if k else float("nan")
    fin = e[np.isfinite(e)]
    med = float(np.median(fin)) if len(fin) else float("nan")
    return (f"{name:32s} {n:6d} {k:6d} {100 * hit:8.1f}% {100 * none:8.1f}% {100 * med:9.1f} cm")


def cmd_evaluate_receiver(args: argparse.Namespace) -> int:
    from handoverkit.cli.receiver_cmd import run_bags, save_overlay
    from handoverkit.perception.legs import in_window
    from handoverkit.sensors.laser_bag import person_from_labels

    if not args.tolerance > 0:
        return fail(f"--tolerance must be positive, got {args.tolerance}")
    for b in args.bags:
        if not Path(b).exists():
            return fail(f"no such bag: {b}")
    from handoverkit.cli.receiver_cmd import config_from

    t0 = time.perf_counter()
    per_bag: dict[str, tuple[int, list[float]]] = {}
    try:
        c = config_from(args)
        for res in run_bags(args.bags, args, labels_topic=args.labels_topic):
            person = person_from_labels(res.bag_scan.labels_m)
            n, errs = per_bag.setdefault(str(res.bag), (0, []))
            inside = person is not None and in_window(person, c.range_min_m, c.range_max_m, c.angle_min_rad,
                                                      c.angle_max_rad)
            if inside:
                e = res.tracked.estimate
                errs.append(math.inf if e is None else float(np.linalg.norm(e.position_m - person)))
            per_bag[str(res.bag)] = (n + 1, errs)
            if args.pictures and res.bag_scan.index % args.every == 0:
                save_overlay(res, Path(args.pictures), c, person)
    except HandoverkitError as exc:
        return fail(str(exc))
    except OSError as exc:
        return fail(f"cannot write the pictures: {exc.strerror or exc}")
    print(f"receiver ({c.method}) vs labelled legs: window {c.range_min_m}-{c.range_max_m} m, "
          f"{math.degrees(c.angle_min_rad):.0f} to {math.degrees(c.angle_max_rad):.0f} deg; hit = within "
          f"{args.tolerance} m of the labelled person")
    print(f"{'bag':32s} {'scans':>6s} {'in win':>6s} {'hits':>9s} {'no est.':>9s} {'median err':>12s}")
    all_n, all_e = 0, []
    for bag, (n, errs) in per_bag.items():
        print(summary_line(Path(bag).name, n, errs, args.tolerance))
        all_n += n
        all_e += errs
    if len(per_bag) > 1:
        print(summary_line("all", all_n, all_e, args.tolerance))
    print(f"{time.perf_counter() - t0:.1f} s" + (f"; pictures in {args.pictures}" if args.pictures else ""))
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add `receiver` to the kinds of `handoverkit evaluate`."""
    from handoverkit.cli.receiver_cmd import add_window_args

    p = sub.add_parser("receiver", help="the receiver from a laser against labelled legs in ROS 1/2 bags",
                       description="Share of scans with the receiver estimate within 0.2 m of the labelled "
                                   "person (legs' midpoint), per bag, with a picture per scan.")
    p.add_argument("bags", nargs="+", metavar="BAG", help="ROS 1 .bag files or ROS 2 bag folders with labels")
    p.add_argument("--labels-topic", default="/leg_cluster_positions", metavar="T",
                   help="geometry_msgs/PoseArray of labelled legs, one message per scan (default "
                        "/leg_cluster_positions)")
    p.add_argument("--tolerance", type=float, default=0.2, metavar="M", help="hit radius (default 0.2 m)")
    p.add_argument("--pictures", metavar="DIR", help="write a picture per scan here")
    p.add_argument("--every", type=int, default=1, metavar="K", help="a picture of every K-th scan (default 1)")
    add_window_args(p)
    p.set_defaults(func=cmd_evaluate_receiver)
