"""Recordings of episodes for viewers (rerun's .rrd, ROS 2 MCAP): what their formats share.

A format records one episode through the hooks of `bench.episode.run_episode`: `on_robot` wraps
the robot (to see what it senses: frames, joints, wrench), `on_step` sees the world after every
period (a camera the robot lacks, the simulator's truth) and, through `PolicyWatch`, what the
policy decided (its phases, its perception, its plan); `close(outcome)` ends the file.
The formats themselves and running episodes recorded in them are in bench/recordings.py, above
the format modules (which import this one).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from handoverkit.core.camera import RGBDFrame

if TYPE_CHECKING:
    from handoverkit.bench.episode import EpisodeJob
    from handoverkit.control.robots.base import Robot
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


def recording_paths(path: str | Path, jobs: Sequence[EpisodeJob], suffix: str) -> list[Path]:
    """One file per episode: `path` itself for a single episode, otherwise
    `STEM_SCENE_OBJECT_SEED` + its suffix (or `suffix`) beside it."""
    p = Path(path)
    if len(jobs) == 1:
        return [p]
    return [p.with_name(f"{p.stem}_{j.spec.scene_name}_{j.spec.scene.object}_{j.spec.seed}{p.suffix or suffix}") for j in jobs]


__all__ = ["IMAGE_PERIOD_S", "STEP_PERIOD_S", "CameraWatch", "EpisodeRecording", "Every", "PolicyNews", "PolicyWatch",
           "recording_paths"]
