"""The recording formats (`RECORDING_FORMATS`, by the name of their flag: rerun's .rrd, ROS 2 MCAP)
and episodes run recorded in any set of them: `run_jobs_recorded` runs episodes in this process,
one file per episode and format (`recording.recording_paths`). Above the format modules
(bench/rerun_log.py, bench/mcap_log.py), which share bench/recording.py."""
from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from handoverkit.bench.recording import EpisodeRecording, recording_paths
from handoverkit.core.errors import ConfigError
from handoverkit.core.registry import Registry

if TYPE_CHECKING:
    from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
    from handoverkit.control.robots.base import Robot
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.core.outcomes import EpisodeOutcome
    from handoverkit.sim.world import SimWorld


@dataclass(frozen=True, kw_only=True)
class RecordingFormat:
    suffix: str  # the file name's ending, e.g. ".rrd"
    open: Callable[[Path, str, Callable[[], Any]], EpisodeRecording]  # (path, the recording's name, the policy so far)
    check: Callable[[Path], None]  # before any episode runs: the extra is installed, the path can be written
    viewer: str  # how to open a file, for the command's last lines


RECORDING_FORMATS: Registry[RecordingFormat] = Registry("recording format")


class Recordings:
    """Several recordings of one episode as one set of hooks."""

    def __init__(self, recordings: Sequence[EpisodeRecording]) -> None:
        self.recordings = list(recordings)

    def on_robot(self, robot: Robot) -> Robot:
        for rec in self.recordings:
            robot = rec.on_robot(robot)
        return robot

    def on_step(self, world: SimWorld) -> None:
        for rec in self.recordings:
            rec.on_step(world)

    def close(self, outcome: EpisodeOutcome | None) -> None:
        for rec in self.recordings:
            rec.close(outcome)

    def run(self, spec: EpisodeSpec, make_policy: Callable[[], Any], *, also: Callable[[SimWorld], None] | None = None,
            **kwargs: Any) -> EpisodeOutcome:
        """`run_episode` with these recordings' hooks (`also`: another on_step hook, called first);
        the recordings are closed after it, with its outcome, or without one when it raises."""
        from handoverkit.bench.episode import run_episode

        def on_step(world: SimWorld) -> None:
            if also is not None:
                also(world)
            self.on_step(world)

        outcome = None
        try:
            # run_episode drives what on_robot returns only through the Robot interface
            on_robot = cast("Callable[[SimRobot], SimRobot]", self.on_robot)
            outcome = run_episode(spec, make_policy, on_step=on_step, on_robot=on_robot, **kwargs)
        finally:
            self.close(outcome)
        return outcome


def check_recordings(paths: Mapping[str, str | Path]) -> None:
    """Every file of `paths` (format name: file) can be written, its format's extra is installed."""
    for f, p in paths.items():
        RECORDING_FORMATS.get(f).check(Path(p))


def open_recordings(paths: Mapping[str, str | Path], name: str, policy: Callable[[], Any]) -> Recordings:
    """A recording per format in `paths` (format name: file); every path checked before any file is opened."""
    check_recordings(paths)
    opened: list[EpisodeRecording] = []
    try:
        for f, p in paths.items():
            opened.append(RECORDING_FORMATS.get(f).open(Path(p), name, policy))
    except BaseException:
        Recordings(opened).close(None)
        raise
    return Recordings(opened)


def run_jobs_recorded(jobs: Sequence[EpisodeJob], paths: Mapping[str, str | Path], *,
                      workers: int = 1) -> Iterator[EpisodeOutcome]:
    """`handoverkit episode --rerun FILE.rrd --mcap FILE.mcap`: the episodes one after the other in
    this process, each recorded in every format of `paths` to its file of `recording_paths`
    (every path checked before any episode runs)."""
    if workers != 1:
        flags = " and ".join(f"--{f}" for f in paths)
        raise ConfigError(f"{flags} record the episodes in this process: leave --jobs at 1")
    per_job = [{f: q for f, q in zip(paths, qs)}
               for qs in zip(*(recording_paths(p, jobs, RECORDING_FORMATS.get(f).suffix) for f, p in paths.items()))]
    for files in per_job:
        check_recordings(files)
    return (run_job_recorded(job, files) for job, files in zip(jobs, per_job))


def run_job_recorded(job: EpisodeJob, paths: Mapping[str, str | Path]) -> EpisodeOutcome:
    """`bench.episode.run_job` in this process, recorded in each format of `paths` (format name: file)."""
    from handoverkit.bench.policies import POLICIES

    entry = POLICIES.get(job.policy)
    holder: dict[str, Any] = {}

    def make() -> Any:
        holder["policy"] = entry.build(overrides=job.overrides)
        return holder["policy"]

    recordings = open_recordings(paths, f"{job.spec.scene_name}/{job.policy}/{job.spec.seed}", lambda: holder.get("policy"))
    return recordings.run(job.spec, make, record_dir=Path(job.record_dir) if job.record_dir else None,
                          overrides=job.overrides)


def _check_rerun(path: Path) -> None:
    from handoverkit.bench.rerun_log import check_rerun

    check_rerun(path)


def _open_rerun(path: Path, name: str, policy: Callable[[], Any]) -> EpisodeRecording:
    from handoverkit.bench.rerun_log import EpisodeRerun, RerunLogger

    return EpisodeRerun(RerunLogger(path, name=name), policy)


def _check_mcap(path: Path) -> None:
    from handoverkit.bench.mcap_log import check_mcap_path

    check_mcap_path(path)


def _open_mcap(path: Path, name: str, policy: Callable[[], Any]) -> EpisodeRecording:
    from handoverkit.bench.mcap_log import EpisodeMcap, McapLogger

    return EpisodeMcap(McapLogger(path, name=name), policy)


# The format modules are imported only when a recording is made: rerun-sdk is an optional extra.
RECORDING_FORMATS.add("rerun", RecordingFormat(suffix=".rrd", open=_open_rerun, check=_check_rerun,
                                               viewer="open with `rerun FILE.rrd`"))
RECORDING_FORMATS.add("mcap", RecordingFormat(suffix=".mcap", open=_open_mcap, check=_check_mcap,
                                              viewer="open in Foxglove, or `ros2 bag play FILE.mcap`"))

__all__ = ["RECORDING_FORMATS", "RecordingFormat", "Recordings", "check_recordings", "open_recordings", "run_job_recorded",
           "run_jobs_recorded"]
