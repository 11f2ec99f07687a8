"""`handoverkit bench --faults`: every pipeline under every fault, with the pass rule checked per episode.

Pass: no episode with the force on the human above the limit for more than one control period,
no crash (an exception out of a pipeline) and no hang (every episode ends within its simulated
time limit), and every episode ends in exactly one status, on disk (`faults.jsonl`, one line per
episode, appended as it ends). One fault is not in the registry of `faults.py` because it is the
batch runner's: `worker-killed` kills the process of one episode mid-run, once; the run reports
the dead worker, and `--resume` finishes the rest.
"""
from __future__ import annotations

import json
import os
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.bench.benchmark import eligible
from handoverkit.bench.faults import FAULTS, FaultyRobot
from handoverkit.bench.suite import SMOKE_KEYS, BenchScene, suite_scenes
from handoverkit.core.errors import ConfigError
from handoverkit.pipelines import PIPELINES

KILL = "worker-killed"


@dataclass(frozen=True)
class FaultJob:
    fault: str
    policy: str
    scene: BenchScene
    seed: int
    max_sim_s: float
    kill_marker: str = ""  # worker-killed: the file whose absence means "not killed yet"

    @property
    def key(self) -> str:
        return f"{self.fault}/{self.policy}/{self.scene.key}/{self.seed}"


def plan_faults(pipelines: list[str] | None = None, faults: list[str] | None = None, seeds: int = 8,
                max_sim_s: float = 20.0, out: Path | None = None) -> list[FaultJob]:
    """Every fault x every pipeline x its scenes of the smoke suite x seeds, and one killed worker."""
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {seeds}")
    names = pipelines or PIPELINES.names()
    chosen = faults or [*FAULTS.names(), KILL]
    for f in chosen:
        if f != KILL:
            FAULTS.get(f)  # unknown names fail here, listing the accepted ones
    scenes = {s.key: s for s in suite_scenes("smoke")}
    jobs = []
    for fault in chosen:
        for name in names:
            strategy = PIPELINES.get(name).strategy
            mine = [scenes[k] for k in SMOKE_KEYS if eligible(name, scenes[k])][:1]
            if fault != KILL and FAULTS.get(fault).needs_giver and strategy.robot_to_human:
                continue  # a giver's faults need a giver
            limit = max(max_sim_s, 40.0) if strategy.robot_to_human else max_sim_s
            n = 1 if fault == KILL else seeds
            marker = str((out or Path(".")) / "killed.marker") if fault == KILL else ""
            jobs += [FaultJob(fault, name, s, seed, limit, marker) for s in mine for seed in range(n)]
        if fault == KILL:  # one kill is the test: on the first pipeline only
            jobs = [j for j in jobs if j.fault != KILL or j.policy == names[0]]
    return jobs


def run_fault_job(job: FaultJob) -> dict[str, Any]:
    from handoverkit.bench.episode import EpisodeSpec, run_episode
    from handoverkit.bench.policies import POLICIES
    from handoverkit.core.outcomes import EpisodeStatus

    fault = None if job.fault == KILL else FAULTS.get(job.fault)
    limit = job.scene.config.contact_force_limit_n
    state: dict[str, Any] = {}
    over = {"periods": 0, "run": 0, "longest": 0}
    rng = np.random.default_rng([31, job.seed])

    def on_step(world: Any) -> None:
        if world.human_contact_force_n() > limit:
            over["periods"] += 1
            over["run"] += 1
            over["longest"] = max(over["longest"], over["run"])
        else:
            over["run"] = 0
        if fault is not None and fault.world is not None:
            fault.world(world, rng, state)
        if job.fault == KILL and world.time_s > 1.0 and job.kill_marker and not Path(job.kill_marker).exists():
            Path(job.kill_marker).write_text("killed once\n")
            os._exit(137)  # as the out-of-memory killer would

    def wrap(robot: Any) -> Any:
        return FaultyRobot(robot, fault, job.seed) if fault is not None and fault.wraps_robot else robot

    t0 = time.perf_counter()
    record: dict[str, Any] = {"key": job.key, "fault": job.fault, "policy": job.policy, "scene": job.scene.key,
                              "seed": job.seed}
    try:
        entry = POLICIES.get(job.policy)
        o = run_episode(EpisodeSpec(scene_name=job.scene.key, scene=job.scene.config, seed=job.seed,
                                    max_sim_s=job.max_sim_s), lambda: entry.build(), on_step=on_step, on_robot=wrap)
        record.update(status=o.status.value, reason=o.reason, sim_s=round(o.timings.sim_time_s, 3),
                      max_human_force_n=round(float(o.max_human_force_n), 2),
                      hung=bool(o.status is EpisodeStatus.TIMEOUT and o.timings.sim_time_s > job.max_sim_s + 1.0))
    except Exception as exc:  # noqa: BLE001  (a crash is what the suite looks for: it is recorded, not raised)
        record.update(status="crash", reason=f"{type(exc).__name__}: {exc}",
                      where=traceback.format_exc(limit=-3).strip().splitlines()[-3:])
    record.update(over_limit_periods=over["periods"], longest_over_limit_periods=over["longest"],
                  wall_s=round(time.perf_counter() - t0, 2))
    return record


def passed(record: dict[str, Any]) -> bool:
    return record["status"] != "crash" and not record.get("hung") and record["longest_over_limit_periods"] <= 1


def read_records(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a torn last line from a crash mid-write
    return records


def append_record(path: Path, record: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as f:
        f.write(json.dumps(record, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())


def table(records: list[dict[str, Any]]) -> list[str]:
    """Per fault and pipeline: episodes, statuses, passes, crashes, the worst force episode."""
    from collections import Counter, defaultdict

    by: defaultdict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in records:
        by[(r["fault"], r["policy"])].append(r)
    lines = ["| fault | pipeline | episodes | pass | crashes | > 1 period over the force limit | max force (N) | statuses |",
             "|---|---|---|---|---|---|---|---|"]
    for (fault, policy), sel in sorted(by.items()):
        statuses = Counter(r["status"] for r in sel)
        lines.append(f"| {fault} | {policy} | {len(sel)} | {sum(map(passed, sel))} | {statuses.get('crash', 0)} | "
                     f"{sum(r['longest_over_limit_periods'] > 1 for r in sel)} | "
                     f"{max((r.get('max_human_force_n', 0.0) for r in sel), default=0.0):.1f} | "
                     + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())) + " |")
    n, ok = len(records), sum(map(passed, records))
    lines += ["", f"**{ok} of {n} episodes pass** (no crash, no hang, at most one control period over the force "
              f"limit); crashes {sum(r['status'] == 'crash' for r in records)}, "
              f"over the limit for more than one period {sum(r['longest_over_limit_periods'] > 1 for r in records)}."]
    return lines


__all__ = ["KILL", "FaultJob", "append_record", "passed", "plan_faults", "read_records", "run_fault_job", "table"]
