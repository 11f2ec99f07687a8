"""Fingerprints of benchmark episodes, to show that a change (a speed-up) leaves them the same.

    .venv/bin/python scripts/episode_fingerprints.py --out before.jsonl [--pipelines a,b] [--episodes 2]
    ... change the code ...
    .venv/bin/python scripts/episode_fingerprints.py --out after.jsonl
    .venv/bin/python scripts/episode_fingerprints.py --compare before.jsonl after.jsonl

A fingerprint is everything an episode's outcome records except wall-clock times: status, reason,
simulated time, largest force on the human, release time, metrics and the event log (events that
report wall-clock seconds are left out). Episodes are taken as scripts/bench_episode_speed.py
takes them (`bench.measure.episode_speed.spread_jobs`): every k-th job of each pipeline's plan.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.measure.fingerprints import compare_fingerprints, write_fingerprints
from handoverkit.core.errors import HandoverkitError

ALL = "soft-open-palm,soft-baseline-pinch,dexterous-ahg,fed-hanet-fpp,fed-hanet-mv,r2h-rule,r2h-observation,r2h-random"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="write the fingerprints here (JSON lines)")
    ap.add_argument("--compare", type=Path, nargs=2, metavar=("A", "B"), help="compare two fingerprint files")
    ap.add_argument("--pipelines", default=ALL, help="comma-separated registered pipelines (default every one)")
    ap.add_argument("--episodes", type=int, default=2, help="episodes per pipeline (default 2)")
    ap.add_argument("--suite", default="v2", help="a benchmark suite (default v2)")
    args = ap.parse_args(argv)
    try:
        if args.compare:
            differences = compare_fingerprints(*args.compare)
            print("\n".join(differences) if differences else "the same episodes: every fingerprint matches")
            return 1 if differences else 0
        if args.out is None:
            ap.error("give --out FILE to write fingerprints, or --compare A B")
        names = [n.strip() for n in args.pipelines.split(",") if n.strip()]
        write_fingerprints(args.out, names, args.episodes, args.suite,
                           on_episode=lambda line: print(line, file=sys.stderr))
        print(f"fingerprints written to {args.out}")
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
