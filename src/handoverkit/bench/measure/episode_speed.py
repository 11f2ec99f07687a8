"""Wall time per simulated second of whole episodes, per pipeline, on the benchmark's own scenes.

    .venv/bin/python scripts/bench_episode_speed.py [--pipelines soft-open-palm,...] [--episodes 4]

For each pipeline, `--episodes` episodes of the suite (`--suite`, default v2) are taken evenly
spread over its plan (every k-th job: different objects, poses and seeds) and run serially in
this process, without video, exactly as `handoverkit bench` would run them. Per pipeline it
prints the summed wall time over the summed simulated time (the issue's "episode without video
<= 0.5 x its simulated time"; within a few per cent of the episodes' own `timings.total_s`, which
`handoverkit bench` reports), and what the episodes' timings say of the wall time: spent
perceiving (rendering the camera frames and the perception chain) and planning, and the rest
(physics, control, the judge). The wall time includes building each episode's world and the
pipeline (MediaPipe's graphs), as a benchmark run pays it, but not the first import of the
pipeline's modules (a benchmark worker pays that once: a 0.2 s episode before the clock starts
pays it here).
`max_sim_s` cuts every episode short (tests). The machine's load average is printed before and
after: other work on the machine raises every wall time.
"""
from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from handoverkit.core.errors import ConfigError

if TYPE_CHECKING:  # the benchmark's modules are imported when measuring, not with this one
    from handoverkit.bench.benchmark import BenchPlan
    from handoverkit.bench.episode import EpisodeJob

WARM_UP_SIM_S = 0.2


@dataclass(frozen=True, kw_only=True)
class PipelineSpeed:
    pipeline: str
    episodes: int
    sim_s: float
    wall_s: float  # the whole episode calls, world and pipeline construction included
    perception_s: float
    planning_s: float
    statuses: dict[str, int]

    @property
    def ratio(self) -> float:
        return self.wall_s / self.sim_s if self.sim_s > 0 else float("nan")


@dataclass(frozen=True, kw_only=True)
class EpisodeSpeed:
    machine: str
    suite: str
    load_before: tuple[float, float, float]
    load_after: tuple[float, float, float]
    rows: tuple[PipelineSpeed, ...]

    def summary_lines(self) -> list[str]:
        lines = [f"machine: {self.machine}", f"suite {self.suite}, serial, no video; "
                 f"load average before {self.load_before[0]:.2f}, after {self.load_after[0]:.2f}", "",
                 "| pipeline | episodes | simulated (s) | wall (s) | wall / simulated | perceiving (s) | "
                 "planning (s) | rest (s) | statuses |", "|---|---|---|---|---|---|---|---|---|"]
        for r in self.rows:
            rest = r.wall_s - r.perception_s - r.planning_s
            statuses = ", ".join(f"{k} {v}" for k, v in sorted(r.statuses.items()))
            lines.append(f"| {r.pipeline} | {r.episodes} | {r.sim_s:.1f} | {r.wall_s:.1f} | **{r.ratio:.2f}** | "
                         f"{r.perception_s:.1f} | {r.planning_s:.1f} | {rest:.1f} | {statuses} |")
        return lines


def spread_jobs(plan: BenchPlan, name: str, suite: str, episodes: int, max_sim_s: float | None = None) -> list[EpisodeJob]:
    """`episodes` of pipeline `name`'s jobs in a benchmark plan, every k-th (different objects,
    poses and seeds), cut short at `max_sim_s` if given."""
    jobs = [j for j in plan.jobs if j.policy == name]
    if not jobs:
        raise ConfigError(f"pipeline {name!r} has no scene in suite {suite!r}")
    chosen = jobs[::max(1, len(jobs) // episodes)][:episodes]
    if max_sim_s is not None:
        chosen = [replace(j, spec=replace(j.spec, max_sim_s=max_sim_s)) for j in chosen]
    return chosen


def measure_episode_speed(pipelines: list[str], episodes: int = 4, suite: str = "v2", max_sim_s: float | None = None,
                          on_episode: Callable[[str, int, int], None] | None = None) -> EpisodeSpeed:
    from handoverkit.bench.benchmark import plan_bench
    from handoverkit.bench.episode import run_job

    if episodes < 1:
        raise ConfigError(f"--episodes must be at least 1, got {episodes}")
    if not pipelines:
        raise ConfigError("no pipeline to time; name at least one with --pipelines")
    plan = plan_bench(suite, pipelines)
    load_before = os.getloadavg()
    rows = []
    for name in pipelines:
        chosen = spread_jobs(plan, name, suite, episodes, max_sim_s)
        # A benchmark worker imports the pipeline's modules (torch, MediaPipe) once for all its
        # episodes: a short episode before the clock starts pays that here.
        run_job(replace(chosen[0], spec=replace(chosen[0].spec, max_sim_s=WARM_UP_SIM_S)))
        sim = wall = perc = plan_s = 0.0
        statuses: dict[str, int] = {}
        for i, job in enumerate(chosen):
            if on_episode is not None:
                on_episode(name, i + 1, len(chosen))
            t0 = time.perf_counter()
            outcome = run_job(job)
            wall += time.perf_counter() - t0
            t = outcome.timings
            sim += t.sim_time_s
            perc += t.perception_s
            plan_s += t.planning_s
            statuses[outcome.status.value] = statuses.get(outcome.status.value, 0) + 1
        rows.append(PipelineSpeed(pipeline=name, episodes=len(chosen), sim_s=sim, wall_s=wall, perception_s=perc,
                                  planning_s=plan_s, statuses=statuses))
    return EpisodeSpeed(machine=f"{platform.node()} ({os.cpu_count()} cores, {platform.machine()})", suite=suite,
                        load_before=load_before, load_after=os.getloadavg(), rows=tuple(rows))
