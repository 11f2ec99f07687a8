"""Where the force on a person comes from: per episode and per phase, the largest robot-to-human
contact force, the body pair that carries it and the tool's speed at that instant.

    .venv/bin/python scripts/human_force_sources.py --from runs/bench/v2/episodes.jsonl --min-force 100
    .venv/bin/python scripts/human_force_sources.py --suite v2 --pipelines fed-hanet-fpp --match moving --limit 6

    .venv/bin/python scripts/human_force_sources.py --summary runs/bench/v2/episodes.jsonl [MORE.jsonl ...]

`--summary` runs nothing: per pipeline of each results file, the episodes, success and human-contact
rates, the largest force on a person, the episodes above 140 N and those whose try the spine ended
because the arm stayed pressed against the person after giving way ("blocked by the person").
`--from` re-runs the episodes of a results file whose largest force on a person reached
`--min-force` N (or ended in human contact); otherwise the suite's plan for `--pipelines`,
filtered by `--match` (a substring of the scene key). One JSON line per episode on stdout (or
`--out`), with `peak` (the episode's largest force: time, phase, pair, force, tool speed) and
`phases` (the same per phase of the spine). Reads the simulator's contacts: a bench tool, never
part of a pipeline.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.benchmark import plan_bench
from handoverkit.bench.episode import EpisodeJob, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.control.handover import HandoverSpine
from handoverkit.core.outcomes import read_outcomes
from handoverkit.sim.world import SimWorld


def body_pairs(world: SimWorld) -> dict[str, float]:
    """This state's robot-to-human contacts, summed per "robot body | human body"."""
    c = world._contacts()
    m = world.model
    hit, _ = world._pair_force_n("robot", "human")
    out: dict[str, float] = {}
    for i in np.flatnonzero(hit):
        g1, g2 = int(c.geom1[i]), int(c.geom2[i])
        r, h = (g1, g2) if g1 in world.robot_geoms else (g2, g1)
        key = f"{m.geom(r).name or m.body(m.geom_bodyid[r]).name} | {m.body(m.geom_bodyid[h]).name}"
        out[key] = out.get(key, 0.0) + float(c.normal_force_n[i])
    return out


class ForceLog:
    """Fed every period: the peak per phase of the spine, with its pair and the tool's speed."""

    def __init__(self) -> None:
        self.spine: HandoverSpine | None = None
        self.phases: dict[str, dict[str, Any]] = {}
        self.peak: dict[str, Any] = {"force_n": 0.0}
        self._last_tcp: np.ndarray | None = None
        self.over_limit_periods = 0

    def __call__(self, world: SimWorld) -> None:
        tcp = np.array(world.data.site_xpos[world.tcp_site])
        speed = 0.0 if self._last_tcp is None else float(np.linalg.norm(tcp - self._last_tcp) / world.dt)
        self._last_tcp = tcp
        force = world.human_contact_force_n()
        if force <= 0.0:
            return
        if force > world.scene.config.contact_force_limit_n:
            self.over_limit_periods += 1
        phase = self.spine.report.phase if self.spine is not None else "?"
        entry = self.phases.setdefault(phase, {"force_n": 0.0})
        if force > entry["force_n"] or force > self.peak["force_n"]:
            pairs = body_pairs(world)
            top = max(pairs, key=pairs.__getitem__) if pairs else ""
            row = {"force_n": round(force, 1), "t_s": round(world.time_s, 3), "phase": phase, "pair": top,
                   "pairs": {k: round(v, 1) for k, v in sorted(pairs.items(), key=lambda kv: -kv[1])[:4]},
                   "tool_speed_mps": round(speed, 3),
                   "jaw_ctrl": [round(float(world.data.ctrl[a]), 4) for a in world.ee_actuators][:2]}
            if force > entry["force_n"]:
                self.phases[phase] = row
            if force > self.peak["force_n"]:
                self.peak = row


def _jobs(args: argparse.Namespace) -> list[EpisodeJob]:
    names = [n.strip() for n in args.pipelines.split(",") if n.strip()]
    plan = plan_bench(args.suite, names, seeds=args.seeds, max_sim_s=args.max_sim_s)
    jobs = [j for j in plan.jobs if args.match in j.spec.scene_name]
    if args.from_file:
        wanted = {(o.scene, o.policy, o.seed) for o in read_outcomes(Path(args.from_file), skip_bad=True)
                  if o.policy in names and (o.max_human_force_n >= args.min_force or o.status.value == "human_contact")}
        jobs = [j for j in jobs if (j.spec.scene_name, j.policy, j.spec.seed) in wanted]
    return jobs[:args.limit] if args.limit else jobs


def run(job: EpisodeJob) -> dict[str, Any]:
    log = ForceLog()
    entry = POLICIES.get(job.policy)

    def make() -> HandoverSpine:
        built = entry.build(overrides=job.overrides)
        spine = built if isinstance(built, HandoverSpine) else HandoverSpine(built)
        log.spine = spine
        return spine

    outcome = run_episode(job.spec, make, on_step=log)
    return {"scene": job.spec.scene_name, "policy": job.policy, "seed": job.spec.seed, "status": outcome.status.value,
            "max_force_n": round(outcome.max_human_force_n, 1), "over_limit_periods": log.over_limit_periods,
            "peak": log.peak, "phases": log.phases}


def summary(path: Path, limit_n: float = 140.0) -> list[str]:
    """The safety figures per pipeline of one results file, as Markdown table rows."""
    rows: dict[str, list[Any]] = {}
    for o in read_outcomes(path, skip_bad=True):
        rows.setdefault(o.policy, []).append(o)
    out = []
    for name, eps in sorted(rows.items()):
        n = len(eps)
        share = {s: sum(o.status.value == s for o in eps) / n for s in ("success", "human_contact")}
        over = sum(o.max_human_force_n > limit_n for o in eps)
        blocked = sum("blocked by the person" in o.reason for o in eps)
        out.append(f"| {name} | {n} | {100 * share['success']:.1f} % | {100 * share['human_contact']:.1f} % | "
                   f"{max(o.max_human_force_n for o in eps):.1f} | {over} | {blocked} |")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pipelines", default="fed-hanet-fpp,fed-hanet-mv")
    ap.add_argument("--suite", default="v2")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--max-sim-s", type=float, default=30.0)
    ap.add_argument("--match", default="", help="a substring of the scene key (e.g. moving, banana/pinch)")
    ap.add_argument("--from", dest="from_file", default="", help="a results file: re-run its forceful episodes")
    ap.add_argument("--min-force", type=float, default=100.0)
    ap.add_argument("--limit", type=int, default=0, help="at most this many episodes (0: all)")
    ap.add_argument("--out", default="", help="JSON lines here (default stdout)")
    ap.add_argument("--summary", nargs="+", default=[], help="results files: print their safety figures, run nothing")
    args = ap.parse_args(argv)
    if args.summary:
        print("| pipeline | episodes | success | human contact | max force (N) | episodes > 140 N | tries ended as blocked |")
        print("|---|---|---|---|---|---|---|")
        for path in args.summary:
            print(f"| **{path}** | | | | | | |")
            print("\n".join(summary(Path(path))))
        return 0
    jobs = _jobs(args)
    print(f"{len(jobs)} episodes", file=sys.stderr)
    sink: Callable[[str], Any]
    fh = open(args.out, "a") if args.out else None  # noqa: SIM115
    sink = (lambda s: (fh.write(s + "\n"), fh.flush())) if fh else print
    for job in jobs:
        row = run(job)
        sink(json.dumps(row))
        p = row["peak"]
        print(f"{row['policy']} {row['scene']} s{row['seed']}: {row['status']} {row['max_force_n']} N at "
              f"{p.get('phase')} ({p.get('pair')}, tool {p.get('tool_speed_mps')} m/s)", file=sys.stderr)
    if fh:
        fh.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
