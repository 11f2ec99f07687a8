"""Speed of the batch runner: the same seeded episodes serially, in local processes and on Ray.

    .venv/bin/python scripts/bench_batch.py [--episodes 8] [--scene pinch-banana] [--workers 2]

The same N oracle episodes (`--policy`, seeds 0..N-1, full length: 25 simulated seconds at most)
run three times through `run_batch`: serially in this process, with `--workers` local spawned
processes, and on a local Ray of `--workers` CPUs. Every wall time is the whole call, start-up
included (spawning the processes, or starting Ray and its workers), as a command sees it; the
start-up alone is timed first with one trivial job per worker (the imports an episode needs, and
nothing else). Printed per mode: wall time, episodes per hour, speed-up against the serial run,
and episodes per core-hour (per hour divided by the cores the mode uses: 1 serially, `--workers`
otherwise), and the CPU seconds per episode in the process that ran it: a figure that other work on
the machine hardly changes (it only takes the CPU away), so 3600 over it is about what a core of
its own gives. The outcomes of the three runs are compared (status, reason, simulated times,
events): they must be the same, wherever an episode ran. The machine's load average is printed
before and after, since other work on the machine slows every mode's wall time.
"""
from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from handoverkit.core.errors import ConfigError

MODES = ("serial", "local", "ray")


@dataclass(frozen=True, kw_only=True)
class ModeTiming:
    mode: str  # one of MODES
    cores: int
    wall_s: float
    startup_s: float | None  # the start-up alone (trivial jobs); None for the serial run
    cpu_s: float  # CPU seconds (user + system) per episode in the process that ran it, mean

    @property
    def cores_label(self) -> str:
        return "1 process" if self.mode == "serial" else f"{self.cores} {'processes' if self.mode == 'local' else 'Ray workers'}"


@dataclass(frozen=True, kw_only=True)
class BatchSpeed:
    """What `measure_batch_speed` found; `summary_lines()` is the script's report."""

    machine: str
    scene: str
    policy: str
    episodes: int
    statuses: dict[str, int]  # status -> count, of the serial run
    mean_sim_s: float  # simulated seconds per episode, mean
    same_outcomes: bool  # every mode gave the serial run's outcomes
    load_before: tuple[float, float, float]
    load_after: tuple[float, float, float]
    timings: tuple[ModeTiming, ...]

    def per_hour(self, t: ModeTiming) -> float:
        return self.episodes * 3600 / t.wall_s

    def speedup(self, t: ModeTiming) -> float:
        return self.timings[0].wall_s / t.wall_s

    def per_core_hour(self, t: ModeTiming) -> float:
        return self.per_hour(t) / t.cores

    def worker_cpu_s(self) -> float:
        """CPU seconds per episode in a worker (one thread each, as on a cluster): the mean over the
        parallel modes (the serial run's, where it is the only one)."""
        parallel = [t.cpu_s for t in self.timings if t.mode != "serial"] or [self.timings[0].cpu_s]
        return sum(parallel) / len(parallel)

    def cpu_per_core_hour(self) -> float:
        """Episodes a core that is not shared runs in an hour: 3600 s over a worker's CPU seconds
        per episode, whatever else was running on the machine."""
        return 3600 / self.worker_cpu_s()

    def summary_lines(self) -> list[str]:
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(self.statuses.items()))
        lines = [self.machine,
                 f"load average (1, 5, 15 min): before {_load(self.load_before)}, after {_load(self.load_after)}",
                 f"{self.episodes} episodes of {self.policy} on {self.scene} (seeds 0..{self.episodes - 1}): {outcomes}; "
                 f"{self.mean_sim_s:.1f} simulated s per episode",
                 f"same outcomes in every mode (status, reason, simulated times, events): {'yes' if self.same_outcomes else 'NO'}",
                 f"{'mode':8s} {'cores':15s} {'wall s':>8s} {'start-up s':>10s} {'episodes/h':>10s} {'speed-up':>8s} "
                 f"{'episodes/core-h':>15s} {'CPU s/episode':>13s}"]
        for t in self.timings:
            startup = "-" if t.startup_s is None else f"{t.startup_s:.1f}"
            lines.append(f"{t.mode:8s} {t.cores_label:15s} {t.wall_s:8.1f} {startup:>10s} {self.per_hour(t):10.0f} "
                         f"{self.speedup(t):7.2f}x {self.per_core_hour(t):15.0f} {t.cpu_s:13.1f}")
        lines.append(f"CPU time per episode in a worker: {self.worker_cpu_s():.1f} s, so a core of its own runs "
                     f"about {self.cpu_per_core_hour():.0f} episodes per hour")
        return lines


def _load(avg: tuple[float, float, float]) -> str:
    return " ".join(f"{v:.2f}" for v in avg)


def machine_line() -> str:
    return (f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
            f"{len(os.sched_getaffinity(0))} usable by this process")


def _warm(k: int) -> int:
    """A trivial job: the imports an episode needs, so that timing it times a worker's start-up."""
    import handoverkit.bench.episode  # noqa: F401
    import handoverkit.bench.policies  # noqa: F401

    return k


def _timed(job: Any) -> tuple[Any, float]:
    """`run_job(job)` and the CPU seconds it took in the process that ran it."""
    from handoverkit.bench.episode import run_job

    t = time.process_time()
    outcome = run_job(job)
    return outcome, time.process_time() - t


def _facts(outcomes: list) -> dict:
    return {o.seed: (o.status, o.reason, o.timings.sim_time_s, o.release_time_s, [tuple(e) for e in o.events])
            for o in outcomes}


def measure_batch_speed(episodes: int = 8, scene: str = "pinch-banana", policy: str = "oracle-parallel-jaw",
                        workers: int = 2, max_sim_s: float = 25.0, modes: tuple[str, ...] = MODES,
                        progress: bool = False, on_mode: Callable[[str], None] | None = None) -> BatchSpeed:
    """Run the same `episodes` seeded episodes in each of `modes` (serial first: the reference)."""
    from handoverkit.bench.batch import run_batch
    from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
    from handoverkit.bench.policies import POLICIES
    from handoverkit.sim.scenes import SCENES

    if episodes < 1 or workers < 1:
        raise ConfigError(f"episodes and workers must be at least 1, got {episodes} and {workers}")
    if not modes or modes[0] != "serial" or any(m not in MODES for m in modes):
        raise ConfigError(f"modes must start with serial and be among {', '.join(MODES)}, got {modes}")
    config = SCENES.get(scene)
    POLICIES.get(policy)
    jobs = [EpisodeJob(spec=EpisodeSpec(scene_name=scene, scene=config, seed=s, max_sim_s=max_sim_s), policy=policy)
            for s in range(episodes)]
    load_before = os.getloadavg()
    timings, facts, serial = [], [], []
    for mode in modes:
        if on_mode is not None:
            on_mode(mode)
        cores = 1 if mode == "serial" else workers
        backend = "ray" if mode == "ray" else "local"
        startup = None
        if mode != "serial":
            t = time.perf_counter()
            list(run_batch(_warm, range(cores), workers=cores, backend=backend, progress=False))
            startup = time.perf_counter() - t
        t = time.perf_counter()
        runs = list(run_batch(_timed, jobs, workers=cores, backend=backend, desc=mode, progress=progress))
        wall = time.perf_counter() - t
        outcomes = [o for o, _ in runs]
        timings.append(ModeTiming(mode=mode, cores=cores, wall_s=wall, startup_s=startup,
                                  cpu_s=sum(c for _, c in runs) / len(runs)))
        facts.append(_facts(outcomes))
        if mode == "serial":
            serial = outcomes
    statuses: dict[str, int] = {}
    for o in serial:
        statuses[o.status.value] = statuses.get(o.status.value, 0) + 1
    return BatchSpeed(machine=machine_line(), scene=scene, policy=policy, episodes=episodes, statuses=statuses,
                      mean_sim_s=sum(o.timings.sim_time_s for o in serial) / len(serial),
                      same_outcomes=all(f == facts[0] for f in facts), load_before=load_before,
                      load_after=os.getloadavg(), timings=tuple(timings))
