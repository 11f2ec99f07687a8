"""The one protocol every episode ends in: a single status, its timings and its seed."""
from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import MISSING, asdict, dataclass, field, fields
from enum import Enum
from pathlib import Path
from typing import Any, cast


class EpisodeStatus(str, Enum):
    SUCCESS = "success"
    HUMAN_CONTACT = "human_contact"  # contact force on the human above the limit
    OBJECT_DROP = "object_drop"
    TIMEOUT = "timeout"
    GRASP_FAILURE = "grasp_failure"
    PLANNING_FAILURE = "planning_failure"
    PERCEPTION_FAILURE = "perception_failure"
    WRONG_ORIENTATION = "wrong_orientation"  # robot-to-human only


@dataclass(frozen=True, kw_only=True)
class Timings:
    """Wall-clock seconds spent in each stage, and simulated seconds of the whole episode."""

    perception_s: float = 0.0
    planning_s: float = 0.0
    execution_s: float = 0.0
    total_s: float = 0.0
    sim_time_s: float = 0.0


@dataclass(frozen=True, kw_only=True)
class EpisodeOutcome:
    episode_id: str
    scene: str
    policy: str
    seed: int
    status: EpisodeStatus
    reason: str
    timings: Timings
    max_human_force_n: float
    # Simulated s at which the simulated giver let go: the simulator's truth, which the robot never
    # sees; its own decision is the "release sensed" event, later by the sensing latency (or earlier when
    # wrong: metrics.sensing.release_decision_correct). None: no giver, or it never let go.
    release_time_s: float | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    events: list[Any] = field(default_factory=list)  # (sim time s, event name) pairs

    def to_json(self) -> str:
        d = asdict(self)
        d["status"] = self.status.value
        return json.dumps(d, sort_keys=True)

    @staticmethod
    def from_json(line: str) -> EpisodeOutcome:
        """One results line, every field checked (ValueError naming the field otherwise)."""
        d = json.loads(line)
        if not isinstance(d, dict):
            raise ValueError(f"expected a JSON object, got {type(d).__name__}")
        _check_fields(d)
        d["status"] = EpisodeStatus(d["status"])
        d["timings"] = Timings(**d["timings"])
        return EpisodeOutcome(**d)


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


_OUTCOME_FIELDS = {f.name for f in fields(EpisodeOutcome)}
_TIMING_FIELDS = {f.name for f in fields(Timings)}


def _check_fields(d: dict[str, Any]) -> None:
    unknown = sorted(set(d) - _OUTCOME_FIELDS)
    missing = sorted(f.name for f in fields(EpisodeOutcome) if f.name not in d and f.default is MISSING
                     and f.default_factory is MISSING)
    if unknown or missing:
        raise ValueError(f"{'unknown field ' + ', '.join(unknown) if unknown else 'missing ' + ', '.join(missing)}"
                         f"; an episode result has {', '.join(sorted(_OUTCOME_FIELDS))}")
    for key in ("episode_id", "scene", "policy", "reason"):
        if not isinstance(d[key], str):
            raise ValueError(f"{key}: expected a string, got {d[key]!r}")
    if isinstance(d["seed"], bool) or not isinstance(d["seed"], int):
        raise ValueError(f"seed: expected a whole number, got {d['seed']!r}")
    if d["status"] not in {s.value for s in EpisodeStatus}:
        raise ValueError(f"status: {d['status']!r}; accepted: {', '.join(s.value for s in EpisodeStatus)}")
    if not (_number(d["max_human_force_n"]) and d["max_human_force_n"] >= 0):
        raise ValueError(f"max_human_force_n: expected a finite number >= 0 (N), got {d['max_human_force_n']!r}")
    if d.get("release_time_s") is not None and not _number(d["release_time_s"]):
        raise ValueError(f"release_time_s: expected a finite number (s) or null, got {d['release_time_s']!r}")
    t = d["timings"]
    if not isinstance(t, dict) or set(t) - _TIMING_FIELDS:
        extra = sorted(set(t) - _TIMING_FIELDS) if isinstance(t, dict) else [repr(t)]
        raise ValueError(f"timings: expected an object of {', '.join(sorted(_TIMING_FIELDS))}, got {', '.join(extra)}")
    for key, v in t.items():
        if not _number(v) or (key in ("total_s", "sim_time_s") and v < 0):
            raise ValueError(f"timings.{key}: expected a finite number of seconds{' >= 0' * (key in ('total_s', 'sim_time_s'))}, "
                             f"got {v!r}")
    if not isinstance(d.get("metrics", {}), dict):
        raise ValueError(f"metrics: expected an object, got {d['metrics']!r}")
    if not isinstance(d.get("events", []), list):
        raise ValueError(f"events: expected a list of [time (s), name] pairs, got {d['events']!r}")


def outcome_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of one outcome line, shipped as core/outcome_schema.json;
    docs/results_format.md describes the same fields for people."""
    from importlib.resources import files

    return cast(dict[str, Any], json.loads(files("handoverkit.core").joinpath("outcome_schema.json").read_text()))


def append_outcome(path: Path, outcome: EpisodeOutcome) -> None:
    """Append one JSON line and flush it, so that an interrupted run keeps every finished episode."""
    path.parent.mkdir(parents=True, exist_ok=True)
    # After a crash mid-write the file ends in a partial line, which no reader can use: cut it off,
    # so that the file is whole JSON lines again and the next outcome is not glued to it.
    if path.exists() and path.stat().st_size > 0:
        data = path.read_bytes()
        if not data.endswith(b"\n"):
            with path.open("r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)
    with path.open("a", encoding="utf-8") as f:
        f.write(outcome.to_json() + "\n")
        f.flush()


def warn_skipped(message: str) -> None:
    """What a command says of a results file's bad line it skips: one line on stderr."""
    import sys

    print(f"warning: {message}; skipped", file=sys.stderr)


def read_outcomes(path: Path, *, skip_bad: bool = False,
                  warn: Callable[[str], object] | None = None) -> list[EpisodeOutcome]:
    """Read a results file. A torn last line (a crash mid-write: no newline at the end) is
    skipped; any other line that is not an episode raises ResultsError naming the file and the
    line, unless `skip_bad`, which skips it and calls `warn(message)`."""
    from handoverkit.core.errors import ResultsError

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path}: cannot be read as a results file ({exc})") from None
    lines = text.splitlines()
    outcomes = []
    for k, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            outcomes.append(EpisodeOutcome.from_json(line))
        except (json.JSONDecodeError, TypeError, KeyError, ValueError, AttributeError) as exc:
            torn = k == len(lines) and not text.endswith("\n")
            if torn:
                continue
            why = str(exc)[:200] if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            message = f"{path}:{k}: not an episode result ({why}); each line must be one JSON object written by handoverkit"
            if not skip_bad:
                raise ResultsError(message + " (pass --skip-bad to skip such lines)") from None
            if warn is not None:
                warn(message)
    return outcomes
