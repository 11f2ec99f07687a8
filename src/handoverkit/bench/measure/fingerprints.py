"""Episode fingerprints: what an episode's outcome records, less its wall-clock times.

Used by scripts/episode_fingerprints.py to show that a speed-up leaves episodes as they were: on
MuJoCo a difference in the last bit of one control command grows, through the contacts, into a
different episode, so "the same outcome" is checked on the whole record, event by event.
"""
from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from handoverkit.core.errors import ConfigError

# The one event that reports wall-clock seconds (dexterous-ahg's time per module) differs run to run.
_WALL_TIME_EVENT = re.compile(r"^modules over \d+ frame pairs?: ")


def fingerprint(outcome: Any) -> dict[str, Any]:
    d = json.loads(outcome.to_json())
    return {"episode": d["episode_id"], "status": d["status"], "reason": d["reason"],
            "sim_time_s": d["timings"]["sim_time_s"], "max_human_force_n": d["max_human_force_n"],
            "release_time_s": d["release_time_s"], "metrics": d["metrics"],
            "events": [e for e in d["events"] if not _WALL_TIME_EVENT.search(str(e[1]))]}


def write_fingerprints(out: Path, pipelines: list[str], episodes: int = 2, suite: str = "v2",
                       max_sim_s: float | None = None, on_episode: Callable[[str], None] | None = None) -> int:
    from handoverkit.bench.benchmark import plan_bench
    from handoverkit.bench.episode import run_job
    from handoverkit.bench.measure.episode_speed import spread_jobs

    if episodes < 1:
        raise ConfigError(f"--episodes must be at least 1, got {episodes}")
    if not pipelines:
        raise ConfigError("no pipeline named; give at least one with --pipelines")
    plan = plan_bench(suite, pipelines)
    out.parent.mkdir(parents=True, exist_ok=True)
    n = 0
    with out.open("w") as f:
        for name in pipelines:
            for job in spread_jobs(plan, name, suite, episodes, max_sim_s):
                fp = fingerprint(run_job(job))
                f.write(json.dumps(fp, sort_keys=True) + "\n")
                f.flush()  # a crash keeps the episodes already run
                n += 1
                if on_episode is not None:
                    on_episode(f"{fp['episode']}: {fp['status']}, {fp['sim_time_s']:.2f} s simulated")
    return n


def _read(path: Path) -> dict[str, dict[str, Any]]:
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise ConfigError(f"cannot read fingerprints {path}: {e.strerror}") from None
    out = {}
    for i, line in enumerate(lines, 1):
        try:
            d = json.loads(line)
            out[d["episode"]] = d
        except (ValueError, KeyError, TypeError):
            raise ConfigError(f"{path}:{i} is not a fingerprint line (write them with --out)") from None
    return out


def compare_fingerprints(a: Path, b: Path) -> list[str]:
    """One line per difference between two fingerprint files; empty when they match."""
    fa, fb = _read(a), _read(b)
    lines = [f"{e}: only in {a}" for e in fa if e not in fb] + [f"{e}: only in {b}" for e in fb if e not in fa]
    for e in fa:
        if e in fb and fa[e] != fb[e]:
            fields = [k for k in fa[e] if fa[e][k] != fb[e].get(k)]
            lines.append(f"{e}: differs in {', '.join(fields)}")
    return lines
