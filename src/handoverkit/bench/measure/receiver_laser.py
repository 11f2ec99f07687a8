"""How often the laser finds the receiver in cluttered rooms: the seed's nearest-cluster rule against
the robust estimator (handoverkit.perception.receiver_laser).

    .venv/bin/python -m handoverkit.bench.measure.receiver_laser --scans 500 [--seed 0]

Each scan is its own robot-to-human scene (build_scene, no cameras: about 20-70 ms on this machine)
with a receiver 0.7-1.4 m from the robot base inside the scanner's +-55 deg, 1.5-1.95 m tall, facing
the robot within +-17 deg, and a random room (sim.rooms.random_room). Scans cycle through the
categories: no clutter, one clutter kind alone, and "mixed" (each kind with probability 1/2). A hit
is an estimate within `HIT_RADIUS_M` of the person frame's origin (the floor point between the feet,
ReceiverConfig.position_m); a PerceptionError is a miss. The scan is ray-cast with the world's
scanner (sim.world.LASER_POSITION_M, 1 cm noise) after mj_forward; the arm's settling is skipped
because the arm stays above the laser's plane.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from handoverkit.core.errors import ConfigError, HandoverkitError, PerceptionError
from handoverkit.perception.receiver import estimate_receiver
from handoverkit.perception.receiver_laser import ReceiverFilterConfig
from handoverkit.sim.laser import LaserScannerConfig, SimLaserScanner
from handoverkit.sim.receiver import ReceiverConfig
from handoverkit.sim.rooms import KINDS, SCANNER_XY_M, random_room
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import LASER_POSITION_M

HIT_RADIUS_M = 0.2
CATEGORIES = ("none", *KINDS, "mixed")
METHODS = {"nearest (seed)": ReceiverFilterConfig(method="nearest"), "robust": ReceiverFilterConfig()}


def random_receiver(rng: np.random.Generator) -> ReceiverConfig:
    """A receiver the robot can reach and the scanner can see, clear of the robot's table."""
    s = np.array(SCANNER_XY_M)
    while True:
        rho, phi = rng.uniform(0.7, 1.4), math.radians(rng.uniform(-80, 80))
        p = rho * np.array([math.cos(phi), math.sin(phi)])
        d = p - s
        seen = abs(math.atan2(d[1], d[0])) <= math.radians(55) and np.linalg.norm(d) >= 0.45
        if seen and (p[0] >= 0.62 or abs(p[1]) >= 0.7):
            yaw = math.atan2(-p[1], -p[0]) + rng.uniform(-0.3, 0.3)
            return ReceiverConfig(position_m=(float(p[0]), float(p[1])), yaw_rad=yaw, height_m=rng.uniform(1.5, 1.95))


@dataclass(kw_only=True)
class ReceiverLaserResult:
    """Per scan: category, clutter kinds present, and per method the error (inf: no estimate) and time."""

    scans: int
    seed: int
    categories: list[str] = field(default_factory=list)
    kinds: list[tuple[str, ...]] = field(default_factory=list)
    errors_m: dict[str, list[float]] = field(default_factory=lambda: {m: [] for m in METHODS})
    times_ms: dict[str, list[float]] = field(default_factory=lambda: {m: [] for m in METHODS})
    build_ms: list[float] = field(default_factory=list)
    wall_s: float = 0.0
    machine: str = ""
    cores: int = 0

    def hit_rate(self, method: str, rows: Sequence[int]) -> float:
        e = np.array(self.errors_m[method])[list(rows)]
        return float(np.mean(e < HIT_RADIUS_M)) if len(e) else float("nan")

    def summary_lines(self) -> list[str]:
        names = list(METHODS)
        lines = [f"{self.scans} scans, seed {self.seed}, hit = estimate within {HIT_RADIUS_M} m of the receiver; "
                 f"{self.wall_s:.0f} s in all on {self.machine}, {self.cores} cores (shared)",
                 f"{'clutter':22s} {'n':>4s} " + " ".join(f"{m:>15s}" for m in names)
                 + "   no estimate (" + ", ".join(names) + ")"]

        def row(label: str, rows: list[int]) -> str:
            miss = [sum(math.isinf(self.errors_m[m][k]) for k in rows) for m in names]
            return (f"{label:22s} {len(rows):4d} " + " ".join(f"{100 * self.hit_rate(m, rows):14.1f}%" for m in names)
                    + "   " + ", ".join(str(x) for x in miss))

        for cat in CATEGORIES:
            rows = [k for k, c in enumerate(self.categories) if c == cat]
            if rows:
                lines.append(row(cat + (" (alone)" if cat in KINDS else ""), rows))
        for kind in KINDS:
            rows = [k for k, (c, ks) in enumerate(zip(self.categories, self.kinds)) if c == "mixed" and kind in ks]
            if rows:
                lines.append(row(f"mixed, with {kind}", rows))
        lines.append(row("all", list(range(len(self.categories)))))
        for m in names:
            e = np.array(self.errors_m[m])
            t = np.array(self.times_ms[m])
            hits = e[e < HIT_RADIUS_M]
            lines.append(f"{m}: median error of hits {100 * np.median(hits) if len(hits) else float('nan'):.1f} cm; "
                         f"time per estimate (least of 3) median {np.median(t):.2f} ms, p95 {np.percentile(t, 95):.2f} ms, "
                         f"max {t.max():.2f} ms")
        b = np.array(self.build_ms)
        lines.append(f"scene build + ray cast per scan: median {np.median(b):.0f} ms")
        return lines


def measure_receiver_laser(scans: int = 500, seed: int = 0) -> ReceiverLaserResult:
    if not isinstance(scans, int) or scans < 1:
        raise ConfigError(f"scans must be a positive integer, got {scans!r}")
    rng = np.random.default_rng(seed)
    base = dataclasses.replace(SCENES.get("robot-to-human-hammer"), cameras=())
    laser = LaserScannerConfig(position_m=LASER_POSITION_M)
    res = ReceiverLaserResult(scans=scans, seed=seed)
    start = time.perf_counter()
    for k in range(scans):
        cat = CATEGORIES[k % len(CATEGORIES)]
        receiver = random_receiver(rng)
        kinds = None if cat == "mixed" else ([] if cat == "none" else [cat])
        room = random_room(rng, receiver, kinds)
        t0 = time.perf_counter()
        built = build_scene(dataclasses.replace(base, receiver=receiver, room=room))
        data = mujoco.MjData(built.model)
        mujoco.mj_forward(built.model, data)
        scan = SimLaserScanner(built.model, laser).scan(data, rng)
        res.build_ms.append(1e3 * (time.perf_counter() - t0))
        res.categories.append(cat)
        res.kinds.append(room.kinds)
        truth = np.array(receiver.position_m)
        for name, cfg in METHODS.items():
            best = math.inf
            for _ in range(3):  # the least of three: the machine is shared, the others wait on it
                t1 = time.perf_counter()
                try:
                    err = float(np.linalg.norm(estimate_receiver(scan, cfg).position_m - truth))
                except PerceptionError:
                    err = math.inf
                best = min(best, time.perf_counter() - t1)
            res.times_ms[name].append(1e3 * best)
            res.errors_m[name].append(err)
    res.wall_s = time.perf_counter() - start
    res.machine, res.cores = platform.machine(), len(os.sched_getaffinity(0))
    return res


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--scans", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        res = measure_receiver_laser(args.scans, args.seed)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(res.summary_lines()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["CATEGORIES", "HIT_RADIUS_M", "ReceiverLaserResult", "main", "measure_receiver_laser", "random_receiver"]
