"""Which offers of a bench suite hold: the giver keeps the object for 2 s while nobody takes it.

    .venv/bin/python scripts/check_offers.py [--suite v1] [--seeds 5] [--jobs 2] [--write]

Prints every (scene, seed) whose object falls or slides off the giver's hand (bench/offers.py).
`--write` stores the seeds that hold per scene in src/handoverkit/bench/suite_offers.json, the table
suite v2 takes its seeds from (so v2 is v1 without the offers that measure the scene, not the robot).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.offers import check_offer
from handoverkit.bench.suite import OFFERS_FILE, suite_scenes
from handoverkit.core.errors import HandoverkitError

_SCENES: dict = {}


def _check(job: tuple[str, str, int]) -> tuple[str, int, bool, str]:
    suite, key, seed = job
    if not _SCENES:
        _SCENES.update({s.key: s for s in suite_scenes(suite)})
    c = check_offer(_SCENES[key].config, seed)
    return key, seed, c.holds, c.reason


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="v1")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per scene (default 5)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--write", action="store_true", help=f"write the seeds that hold to {OFFERS_FILE.name}")
    args = ap.parse_args(argv)
    try:
        if not 1 <= args.seeds <= 100 or not 1 <= args.jobs <= 64:
            raise HandoverkitError(f"--seeds must be in [1, 100] and --jobs in [1, 64], got {args.seeds}, {args.jobs}")
        scenes = [s for s in suite_scenes(args.suite) if s.config.giver is not None]
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    jobs = [(args.suite, s.key, seed) for s in scenes for seed in range(args.seeds)]
    with Pool(args.jobs) as pool:
        results = pool.map(_check, jobs, chunksize=4)
    bad = [r for r in results if not r[2]]
    print(f"{len(results)} offers ({len(scenes)} scenes x {args.seeds} seeds) in {time.perf_counter() - t0:.0f} s: "
          f"{len(bad)} do not hold")
    for key, seed, _, reason in bad:
        print(f"  {key} seed {seed}: {reason}")
    if args.write:
        table = {s.key: [seed for key, seed, ok, _ in results if key == s.key and ok] for s in scenes}
        Path(OFFERS_FILE).write_text(json.dumps({"suite": args.suite, "seeds_checked": args.seeds, "offers": table},
                                                indent=1) + "\n")
        print(f"wrote {OFFERS_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
