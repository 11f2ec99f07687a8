"""`handoverkit receiver BAG... [--scan-topic T] --out FILE.jsonl [--overlay PNG_DIR]`: the receiver's
position in every scan of ROS 1 / ROS 2 bags (sensor_msgs/LaserScan), tracked across scans.

One JSON line per scan, written and flushed as it is computed (a crash keeps what was done):
`bag`, `index`, `time_s`, and either `x_m`, `y_m` (scanner frame), `range_m`, `bearing_rad`,
`n_legs`, `confidence`, `predicted` (the receiver was not seen in this scan: its track's prediction),
or `x_m: null` with `reason`. Progress goes to stderr. Errors are one line, exit status 2.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from handoverkit.cli.messages import fail
from handoverkit.core.errors import HandoverkitError

__all__ = ["ScanResult", "add_parser", "add_window_args", "cmd_receiver", "config_from", "run_bags", "save_overlay"]


@dataclass(frozen=True)
class ScanResult:
    bag: Path
    bag_scan: Any  # sensors.laser_bag.BagScan
    tracked: Any  # perception.person_receiver.TrackedEstimate

    def record(self) -> dict[str, Any]:
        s, t = self.bag_scan, self.tracked
        row: dict[str, Any] = {"bag": str(self.bag), "index": s.index, "time_s": s.scan.timestamp_s}
        e = t.estimate
        if e is None:
            return {**row, "x_m": None, "y_m": None, "reason": t.reason}
        return {**row, "x_m": round(float(e.position_m[0]), 4), "y_m": round(float(e.position_m[1]), 4),
                "range_m": round(e.range_m, 4), "bearing_rad": round(e.bearing_rad, 5), "n_legs": e.n_legs,
                "confidence": round(e.confidence, 3), "predicted": t.predicted}


def add_window_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scan-topic", metavar="T", help="the LaserScan topic (default: the bag's only one)")
    p.add_argument("--method", default="learned", choices=("learned", "robust", "nearest"),
                   help="learned (default): the leg classifier with tracking; robust, nearest: the single-scan rules")
    p.add_argument("--range-max", type=float, default=2.5, metavar="M",
                   help="the window's far edge in metres (default 2.5: a receiver within the robot's reach)")
    p.add_argument("--fov-deg", type=float, default=120.0, help="the window's width about the scanner's x axis "
                                                                  "(default 120 deg)")
    p.add_argument("--weights", metavar="FILE", help="a leg classifier file (default: the shipped one)")


def config_from(args: argparse.Namespace):
    from handoverkit.perception.receiver_laser import ReceiverFilterConfig

    half = math.radians(args.fov_deg) / 2
    return ReceiverFilterConfig(method=args.method, range_max_m=args.range_max, angle_min_rad=-half,
                                angle_max_rad=half, leg_weights=args.weights)


def run_bags(bags: list[str], args: argparse.Namespace, labels_topic: str | None = None) -> Iterator[ScanResult]:
    """Every scan of every bag, in order, with its tracked estimate (a fresh tracker per bag)."""
    from handoverkit.core.errors import PerceptionError
    from handoverkit.perception.person_receiver import ReceiverTracker, TrackedEstimate, people_in_scan
    from handoverkit.perception.receiver import estimate_receiver
    from handoverkit.sensors.laser_bag import count_scans, read_bag_scans

    config = config_from(args)
    for bag in bags:
        total = count_scans(bag, args.scan_topic)  # also checks the bag and the topic before any work
        tracker = ReceiverTracker(config)
        for s in read_bag_scans(bag, scan_topic=args.scan_topic, labels_topic=labels_topic):
            if config.method == "learned":
                tracked = tracker.update(s.scan)
            else:
                legs, people = people_in_scan(s.scan, config)
                try:
                    tracked = TrackedEstimate(estimate=estimate_receiver(s.scan, config), legs=tuple(legs))
                except PerceptionError as exc:
                    tracked = TrackedEstimate(estimate=None, reason=str(exc), legs=tuple(legs))
            if s.index % 50 == 0 or s.index + 1 == total:
                print(f"{bag}: scan {s.index + 1}/{total}", file=sys.stderr, flush=True)
            yield ScanResult(Path(bag), s, tracked)


def save_overlay(res: ScanResult, out_dir: Path, config: Any, person_m: Any = None) -> Path:
    """A picture of one scan: its returns, the window, legs found, the estimate, and the labels if given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    s, t = res.bag_scan, res.tracked
    r = np.asarray(s.scan.ranges_m, dtype=float)
    a = np.asarray(s.scan.angles_rad, dtype=float)
    ok = np.isfinite(r)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok]), ".", ms=2, color="0.5", label="returns")
    w = np.linspace(config.angle_min_rad, config.angle_max_rad, 50)
    ax.plot(np.r_[0, config.range_max_m * np.cos(w), 0], np.r_[0, config.range_max_m * np.sin(w), 0], "-",
            lw=0.6, color="0.7")
    for k, leg in enumerate(t.legs):
        ax.plot(*leg.center_m, "o", mfc="none", mec="tab:blue", ms=8, label="legs found" if k == 0 else None)
    if s.labels_m is not None and len(s.labels_m):
        ax.plot(s.labels_m[:, 0], s.labels_m[:, 1], "x", color="k", ms=7, label="labelled legs")
    if person_m is not None:
        ax.add_patch(plt.Circle(tuple(person_m), 0.2, fill=False, ls="--", color="k", lw=0.8))
    title = f"{res.bag.name} #{s.index}: "
    if t.estimate is not None:
        e = t.estimate.position_m
        ax.plot(e[0], e[1], "*", color="tab:red", ms=14, label="receiver" + (" (predicted)" if t.predicted else ""))
        title += f"{t.estimate.range_m:.2f} m, {math.degrees(t.estimate.bearing_rad):.0f} deg"
        centre = np.asarray(e, dtype=float)
    else:
        title += "no estimate"
        centre = np.array([config.range_max_m / 2, 0.0])
    half = max(config.range_max_m / 2 + 0.5, 1.5)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, scanner frame)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{res.bag.stem}_{s.index:05d}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def cmd_receiver(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.suffix != ".jsonl":
        return fail(f"--out must name a .jsonl file, got {out}")
    for b in args.bags:
        if not Path(b).exists():
            return fail(f"no such bag: {b}")
    try:
        config = config_from(args)
        out.parent.mkdir(parents=True, exist_ok=True)
        n = found = 0
        with out.open("w") as f:
            for res in run_bags(args.bags, args):
                f.write(json.dumps(res.record()) + "\n")
                f.flush()
                n += 1
                found += res.tracked.estimate is not None
                if args.overlay:
                    save_overlay(res, Path(args.overlay), config)
    except HandoverkitError as exc:
        return fail(str(exc))
    except OSError as exc:
        return fail(f"cannot write {out}: {exc.strerror or exc}")
    print(f"{n} scans, receiver found in {found} ({100 * found / max(n, 1):.1f} %); wrote {out}")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("receiver", help="the receiver's position in every scan of ROS 1/2 laser bags (JSON lines)",
                       description="The receiver (the nearest person in the window, tracked across scans) in every "
                                   "sensor_msgs/LaserScan of the bags; one JSON line per scan, written as it goes.")
    p.add_argument("bags", nargs="+", metavar="BAG", help="ROS 1 .bag files or ROS 2 bag folders")
    p.add_argument("--out", required=True, metavar="FILE.jsonl", help="where the estimates go, one line per scan")
    p.add_argument("--overlay", metavar="PNG_DIR", help="also a picture per scan: points, legs, the estimate")
    add_window_args(p)
    p.set_defaults(func=cmd_receiver)
