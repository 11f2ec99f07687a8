"""Success rate of the oracle parallel-jaw baseline over seeded human-to-robot handovers.

Run:  PYTHONPATH=src python scripts/oracle_rates.py [--episodes 50] [--out DIR] [--jobs 2]

The mix: every object of Table I of the soft-handover paper (seeds/004) offered in a pinch and
in a multi-finger hold, frontal presentation, giver standing still. Episode i uses seed i; the
seed picks the (object, hold) pair round-robin from the list below (so 50 episodes cover every
pair once and the first 17 twice) and the giver's jitter (`jitter_giver`: offer point +-3-4 cm,
roll +-10 deg, pitch +-8 deg).

Left out, because the giver's hand cannot hold them in these postures without intersecting
them (the scene refuses to build, for every seed):
  - clamps (9 x 11.5 x 2.7 cm): both holds; its spread handles pass through the fingers/palm.
  - toy-plush (10 x 12 x 12 cm): both holds; also its 8 cm body is as wide as the 8 cm stroke.
  - blue-lego in a pinch (its 4.3 cm height meets the curled middle finger); it stays in as a
    multi-finger hold.
The plastic chain stays in: the model heaps it into a rigid coil whose links fit the jaws.

Each outcome is appended to DIR/oracle_rates.jsonl as it finishes (an interrupted run keeps the
finished episodes). The summary gives the success rate, the rate per status, per object and per
hold, the median times, and one line per failure with its reason.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from handoverkit.bench.batch import run_batch  # noqa: E402
from handoverkit.bench.episode import EpisodeSpec, run_episode  # noqa: E402
from handoverkit.bench.oracle import OracleParallelJaw  # noqa: E402
from handoverkit.core.errors import HandoverkitError, SceneError  # noqa: E402
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, append_outcome  # noqa: E402
from handoverkit.sim.config import GiverConfig, HoldType, SceneConfig  # noqa: E402
from handoverkit.sim.objects import OBJECTS  # noqa: E402

TABLE_I = "soft-handover table I"
HOLDS = (HoldType.PINCH, HoldType.MULTI_FINGER)
EXCLUDED = {("clamps", HoldType.PINCH), ("clamps", HoldType.MULTI_FINGER),
            ("toy-plush", HoldType.PINCH), ("toy-plush", HoldType.MULTI_FINGER),
            ("blue-lego", HoldType.PINCH)}


def episode_mix() -> list[tuple[str, HoldType]]:
    objects = [n for n in OBJECTS.names() if OBJECTS.get(n).source == TABLE_I]
    return [(o, h) for o in objects for h in HOLDS if (o, h) not in EXCLUDED]


def spec_for(seed: int) -> EpisodeSpec:
    mix = episode_mix()
    obj, hold = mix[seed % len(mix)]
    config = SceneConfig(object=obj, giver=GiverConfig(hold=hold))
    return EpisodeSpec(scene_name=f"{hold.value}-{obj}", scene=config, seed=seed)


def run_one(seed: int) -> EpisodeOutcome | str:
    spec = spec_for(seed)
    try:
        return run_episode(spec, OracleParallelJaw)
    except SceneError as exc:
        return f"{spec.scene_name} seed {seed}: scene could not be built: {exc}"


def _rate(n: int, total: int) -> str:
    return f"{n}/{total} ({100 * n / total:.0f}%)" if total else "0/0"


def summarize(outcomes: list[EpisodeOutcome], errors: list[str]) -> str:
    total = len(outcomes) + len(errors)
    ok = sum(o.status is EpisodeStatus.SUCCESS for o in outcomes)
    lines = [f"oracle-parallel-jaw: success {_rate(ok, total)} over {total} episodes", "", "per status:"]
    counts = Counter(o.status for o in outcomes)
    lines += [f"  {s.value:18s} {_rate(counts[s], total)}" for s in EpisodeStatus if counts[s]]
    if errors:
        lines.append(f"  {'scene_error':18s} {_rate(len(errors), total)}")
    for key, title in (("object", "per object"), ("hold", "per hold")):
        groups: dict[str, list[EpisodeOutcome]] = defaultdict(list)
        for o in outcomes:
            groups[o.metrics[key]].append(o)
        lines += ["", f"{title}:"]
        for name in sorted(groups):
            g = groups[name]
            lines.append(f"  {name:16s} {_rate(sum(o.status is EpisodeStatus.SUCCESS for o in g), len(g))}")
    lines += ["", "median times (s):"]
    for field in ("planning_s", "execution_s", "total_s", "sim_time_s"):
        lines.append(f"  {field:14s} {statistics.median(getattr(o.timings, field) for o in outcomes):.2f}"
                     if outcomes else f"  {field:14s} -")
    releases = [o.release_time_s for o in outcomes if o.release_time_s is not None]
    if releases:
        lines.append(f"  {'release (sim)':14s} {statistics.median(releases):.2f}")
    failures = [o for o in outcomes if o.status is not EpisodeStatus.SUCCESS]
    lines += ["", f"failures ({len(failures) + len(errors)}):"]
    lines += [f"  seed {o.seed:3d} {o.scene:26s} {o.status.value:17s} {o.reason}" for o in failures]
    lines += [f"  {e}" for e in errors]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=50, help="number of seeded episodes (seeds 0..N-1)")
    p.add_argument("--out", type=Path, default=Path("runs/oracle_rates"), help="folder for the JSONL outcomes")
    p.add_argument("--jobs", type=int, default=1, help="episodes run in parallel processes")
    args = p.parse_args(argv)
    path = args.out / "oracle_rates.jsonl"
    outcomes: list[EpisodeOutcome] = []
    errors: list[str] = []
    try:
        # The one batch runner: a worker that dies is reported, not waited for.
        for result in run_batch(run_one, range(args.episodes), workers=args.jobs, desc="oracle episodes"):
            if isinstance(result, str):
                errors.append(result)
            else:
                append_outcome(path, result)
                outcomes.append(result)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(summarize(outcomes, errors))
    print(f"\noutcomes appended to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
