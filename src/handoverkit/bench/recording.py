"""Recordings of episodes for viewers (rerun's .rrd, ROS 2 MCAP): what their formats share.

A format records one episode through the hooks of `bench.episode.run_episode`: `on_robot` wraps
the robot (to see what it senses: frames, joints, wrench), `on_step` sees the world after every
period (a camera the robot lacks, the simulator's truth) and, through `PolicyWatch`, what the
policy decided (its phases, its perception, its plan); `close(outcome)` ends the file.
`run_jobs_recorded` runs episodes in this process with any set of formats, one file per episode
and format (`recording_paths`). The formats are `RECORDING_FORMATS`, by the name of their flag.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError
from handoverkit.core.registry import Registry

if TYPE_CHECKING:
    from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
    from handoverkit.control.robots.base import Robot
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.core.outcomes import EpisodeOutcome
    from handoverkit.sim.world import SimWorld

STEP_PERIOD_S = 0.02  # the robot's state: every 20 ms of its time (the simulated control period is 2 ms)
IMAGE_PERIOD_S = 0.2  # the episode's overview camera image (a camera the pipeline does not read)


class Every:
    """Due once every `period_s` of the recording's time: the first call is due, then the first
    call at least `period_s` after the last due one."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._next_s = -float("inf")

    def due(self, t_s: float) -> bool:
        if t_s + 1e-9 < self._next_s:
            return False
        self._next_s = t_s + self.period_s
        return True


class CameraWatch:
    """A scene camera that only watches the episode (none of the robot's reads): its colour image
    once every `period_s`, without the depth pass that `SimWorld.render` adds (half its time)."""

    def __init__(self, camera: str | None, period_s: float) -> None:
        self.camera, self._due = camera, Every(period_s)

    def frame(self, world: SimWorld) -> RGBDFrame | None:
        """The colour frame when one is due (depth all 0: no reading), else None; None ever after
        for a scene without the camera."""
        if self.camera is None or not self._due.due(world.time_s):
            return None
        if self.camera not in [c.mount.name for c in world.scene.cameras]:
            self.camera = None
            return None
        k = world.camera(self.camera).intrinsics
        return RGBDFrame(rgb=world.render_rgb(self.camera), depth_m=np.broadcast_to(np.float32(0.0), (k.height_px, k.width_px)),
                         intrinsics=k, T_world_camera=world.camera_pose(self.camera), timestamp_s=world.time_s,
                         camera_name=self.camera)


@dataclass(frozen=True, kw_only=True)
class PolicyNews:
    """What changed in the policy since the last poll (None: nothing new)."""

    phase: str | None = None  # the phase it entered
    perception: Any = None  # a new `PerceptionSnapshot`: the frames and chain result it planned from
    plan: Any = None  # its `GraspPlan`, once: the first poll after it planned


class PolicyWatch:
    """Polls a policy (a `HandoverSpine`) after each period for its phase, perception and plan."""

    def __init__(self) -> None:
        self._phase: str | None = None
        self._perception: object = None
        self._planned = False

    def poll(self, policy: Any) -> PolicyNews:
        report = getattr(policy, "report", None)
        phase = str(getattr(report, "phase", "")) or None
        new_phase = phase if phase is not None and phase != self._phase else None
        if new_phase is not None:
            self._phase = new_phase
        perception = getattr(policy, "last_perception", None)
        new_perception = perception if perception is not None and perception is not self._perception else None
        if new_perception is not None:
            self._perception = new_perception
        plan = getattr(policy, "plan", None)
        new_plan = None
        if not self._planned and plan is not None and not callable(plan):  # the spine's GraspPlan, once planned
            self._planned, new_plan = True, plan
        return PolicyNews(phase=new_phase, perception=new_perception, plan=new_plan)


class EpisodeRecording(Protocol):
    """One episode's recording in one format, fed while the episode runs."""

    def on_robot(self, robot: Robot) -> Robot: ...

    def on_step(self, world: SimWorld) -> None: ...

    def close(self, outcome: EpisodeOutcome | None) -> None:
        """The outcome (None: the episode raised), then the file is complete."""


@dataclass(frozen=True, kw_only=True)
class RecordingFormat:
    suffix: str  # the file name's ending, e.g. ".rrd"
    open: Callable[[Path, str, Callable[[], Any]], EpisodeRecording]  # (path, the recording's name, the policy so far)
    check: Callable[[Path], None]  # before any episode runs: the extra is installed, the path can be written
    viewer: str  # how to open a file, for the command's last lines


RECORDING_FORMATS: Registry[RecordingFormat] = Registry("recording format")


def recording_paths(path: str | Path, jobs: Sequence[EpisodeJob], suffix: str) -> list[Path]:
    """One file per episode: `path` itself for a single episode, otherwise
    `STEM_SCENE_OBJECT_SEED` + its suffix (or `suffix`) beside it."""
    p = Path(path)
    if len(jobs) == 1:
        return [p]
    return [p.with_name(f"{p.stem}_{j.spec.scene_name}_{j.spec.scene.object}_{j.spec.seed}{p.suffix or suffix}") for j in jobs]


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

__all__ = ["IMAGE_PERIOD_S", "RECORDING_FORMATS", "STEP_PERIOD_S", "CameraWatch", "EpisodeRecording", "Every", "PolicyNews",
           "PolicyWatch", "RecordingFormat", "Recordings", "check_recordings", "open_recordings", "recording_paths",
           "run_job_recorded", "run_jobs_recorded"]
