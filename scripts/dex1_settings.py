"""dex-1's deliveries (the 15 novel objects x frontal / lateral x seeds) by `dexterous-ahg` with
`--set` overrides of its configuration: how each setting moves the seed's Table II, on the same
scenes and seeds as `handoverkit experiment dex-1` (which runs the defaults). One JSON line per
delivery in --out (resumable: deliveries already there are not run again), then the counts.
The step table in docs/dexterous.md ("What lifted dex-1"):

    .venv/bin/python scripts/dex1_settings.py --seeds 2 --out runs/dex1-settings/sq01 --set squeeze_rad=0.1
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from multiprocessing import get_context
from pathlib import Path

import handoverkit  # noqa: F401  (thread settings before numpy's first use)
from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.experiments.dex import NOVEL, SCENES_BY_POSITION, trial_scene
from handoverkit.bench.policies import POLICIES
from handoverkit.core.errors import HandoverkitError

POLICY = "dexterous-ahg"


def _one(job: tuple[str, str, int, tuple[str, ...]]) -> dict:
    obj, position, seed, overrides = job
    config, hold = trial_scene(obj, position)
    entry = POLICIES.get(POLICY)
    out = run_episode(EpisodeSpec(scene_name=SCENES_BY_POSITION[position], scene=config, seed=seed, max_sim_s=30.0),
                      lambda: entry.build(overrides=overrides))
    return {"object": obj, "position": position, "seed": seed, "hold": hold, "status": out.status.value,
            "reason": out.reason, "max_human_force_n": out.max_human_force_n, "events": out.events}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=2, help="deliveries per object and position (seeds 0..N-1)")
    ap.add_argument("--out", type=Path, required=True, help="folder for episodes.jsonl")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="a dexterous-ahg config override")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.jobs < 1:
        print("error: --seeds and --jobs must be at least 1", file=sys.stderr)
        return 2
    overrides = tuple(args.set)
    try:
        POLICIES.get(POLICY).build(overrides=overrides).close()  # bad --set values fail before any episode
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "episodes.jsonl"
    done = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                r = json.loads(line)
                done[(r["object"], r["position"], r["seed"])] = r
            except (json.JSONDecodeError, KeyError):
                continue  # a line cut by a crash: that delivery runs again
    jobs = [(o, p, s, overrides) for s in range(args.seeds) for o in NOVEL for p in SCENES_BY_POSITION
            if (o, p, s) not in done]
    with get_context("spawn").Pool(args.jobs, maxtasksperchild=4) as pool, path.open("a") as f:
        for i, r in enumerate(pool.imap_unordered(_one, jobs), 1):
            f.write(json.dumps(r) + "\n")
            f.flush()
            done[(r["object"], r["position"], r["seed"])] = r
            print(f"{i}/{len(jobs)} {r['object']} {r['position']} {r['seed']}: {r['status']}", flush=True)
    rows = [r for r in done.values() if r["seed"] < args.seeds]
    counts = Counter(r["status"] for r in rows)
    ok = counts.get("success", 0)
    print(f"{' '.join(overrides) or 'defaults'}: success {ok}/{len(rows)} ({100 * ok / max(len(rows), 1):.0f} %); "
          + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
