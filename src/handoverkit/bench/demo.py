"""The main job: one simulated handover, end to end, recorded into a report folder."""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from handoverkit.bench.episode import EpisodeSpec
from handoverkit.bench.painter import VIDEO_FPS, Painter, start_painter
from handoverkit.bench.policies import POLICIES, effector_mismatch
from handoverkit.bench.recordings import check_recordings, open_recordings
from handoverkit.bench.report import format_markdown, summarize
from handoverkit.bench.timeline import plot_timeline
from handoverkit.bench.visuals import save_png
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.core.outcomes import EpisodeOutcome, append_outcome
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.scenes import SCENES, with_recorded_giver
from handoverkit.sim.world import SimWorld

if TYPE_CHECKING:
    from handoverkit.bench.perception_pictures import PerceptionPicture
    from handoverkit.control.handover import HandoverSpine


@dataclass
class Recorder:
    """Collects forces and phases while an episode runs, and hands the video frames (20 Hz) and a
    snapshot at each new phase to its painter."""

    out: Path
    painter: Painter | None = None
    times_s: list = field(default_factory=list)
    human_force_n: list = field(default_factory=list)
    grip_force_n: list = field(default_factory=list)
    wrist_force_n: list = field(default_factory=list)
    phases_seen: set = field(default_factory=set)
    phase_source: Callable[[], str] = lambda: "running"
    _next_frame_s: float = 0.0

    def __call__(self, world: SimWorld) -> None:
        t = world.time_s
        self.times_s.append(t)
        self.human_force_n.append(world.human_contact_force_n())
        self.grip_force_n.append(world.grasp_contacts()[1])
        self.wrist_force_n.append(float(np.linalg.norm(world.data.sensor("wrist_force").data)))
        if self.painter is None:
            return
        if t >= self._next_frame_s:
            self.painter.frame(world)
            self._next_frame_s += 1.0 / VIDEO_FPS
        phase = self.phase_source()
        if phase not in self.phases_seen:
            self.phases_seen.add(phase)
            self.painter.snapshot(world, f"{len(self.phases_seen):02d}_{phase}")

    def plot_timeline(self, path: Path, outcome: EpisodeOutcome, limit_n: float) -> None:
        plot_timeline(path, self.times_s, self.human_force_n, self.grip_force_n, self.wrist_force_n, outcome, limit_n)


def run_demo(out: Path, scene_name: str = "open-palm-tennis-ball", policy: str = "soft-open-palm", seed: int = 0,
             rerun_path: Path | str | None = None, paint_apart: bool = True,
             overrides: tuple[str, ...] = (), mcap_path: Path | str | None = None,
             giver_motion: GiverMotion | None = None, scene: SceneConfig | None = None,
             camera: str | None = None) -> EpisodeOutcome:
    """Run one episode with recording and write its report folder; with `rerun_path`, also a rerun
    recording of it (bench/rerun_log.py, the viewer extra), with `mcap_path` a ROS 2 MCAP one
    (bench/mcap_log.py). `paint_apart` renders the video and the
    snapshots in a second process (the same pictures; False renders them in this one).
    `overrides`: FIELD=VALUE changes of the policy's config, as `episode --set` takes them;
    `giver_motion`: the giver follows a person's recorded motion (`giver from-video`);
    `scene`: the scene to run (e.g. `compose(scene_name, object=...)`), named `scene_name` in the
    report and the outcome (default: the registered scene of that name); `camera`: the camera of
    the phase images (default front, else the scene's last)."""
    t_start = time.perf_counter()
    entry = POLICIES.get(policy)
    entry.build(overrides=overrides).close()  # bad values fail before anything is written
    if scene is None:
        scene = SCENES.get(scene_name)
    if giver_motion is not None:
        scene = with_recorded_giver(scene, giver_motion, f"scene {scene_name!r}")
    mismatch = effector_mismatch(policy, scene.effector, f"scene {scene_name!r}")
    if mismatch is not None:
        raise ConfigError(mismatch)
    paths = {f: p for f, p in (("rerun", rerun_path), ("mcap", mcap_path)) if p is not None}
    check_recordings(paths)  # so do unwritable recording paths
    out.mkdir(parents=True, exist_ok=True)

    def make_policy():
        return entry.build(overrides=overrides)
    spec = EpisodeSpec(scene_name=scene_name, scene=scene, seed=seed)
    holder: dict = {}

    def make_and_keep():
        holder["policy"] = make_policy()
        return holder["policy"]

    names = [c.name for c in spec.scene.cameras]
    if not names:
        raise ConfigError(f"scene {scene_name!r} has no camera to record the demo with")
    if camera is not None and camera not in names:
        raise UnknownNameError("camera", camera, names)
    # a scene of its own (the dexterous one has only its two handover cameras) records with what it has
    cameras = ("overview" if "overview" in names else names[0], camera or ("front" if "front" in names else names[-1]))
    painter = start_painter(spec.scene, seed, out, out / "episode.mp4", *cameras, apart=paint_apart)
    recorder = Recorder(out=out, painter=painter, phase_source=lambda: holder["policy"].report.phase)
    try:
        recordings = open_recordings(paths, f"demo {scene_name}/{policy}/{seed}", lambda: holder.get("policy"))
        outcome = recordings.run(spec, make_and_keep, also=recorder)
    except BaseException:
        painter.abort()
        raise
    append_outcome(out / "episodes.jsonl", outcome)
    (out / "outcome.json").write_text(json.dumps(json.loads(outcome.to_json()), indent=2))
    # the timeline and the overlay are drawn here while the painter finishes the video
    try:
        recorder.plot_timeline(out / "timeline.png", outcome, spec.scene.contact_force_limit_n)
        picture = _perception_picture(holder["policy"])
        if picture is not None:
            save_png(out / "perception.png", picture.image)
    finally:
        painter.close()
    images = sorted(p.name for p in (out / "images").glob("*.png"))
    lines = [f"# Handover report: {scene_name}", "",
             f"Policy `{policy}`, seed {seed}: **{outcome.status.value}** ({outcome.reason}).", "",
             f"Scene `{scene_name}`: {_parts(scene)}.", "",
             format_markdown(summarize([outcome])), "",
             f"Simulated {outcome.timings.sim_time_s:.1f} s in {outcome.timings.total_s:.1f} s of wall time; the "
             f"report with its video and images was complete {time.perf_counter() - t_start:.1f} s after the start "
             "(they are rendered beside the episode, in a second process; `handoverkit episode` runs the same "
             "episode, with the same outcome, without them); "
             f"largest contact force on the human {outcome.max_human_force_n:.1f} N "
             f"(limit {spec.scene.contact_force_limit_n:.0f} N).", "",
             "Video: [episode.mp4](episode.mp4)", "", "![timeline](timeline.png)", "",
             f"At each phase: the {cameras[1]} camera's colour, a close-up on the object from the view the arm "
             "hides least (for the report), the camera's simulated depth with sensor noise and the ground-truth "
             "segmentation:", ""]
    lines += [f"![{name}](images/{name})" for name in images]
    if picture is not None:
        lines += ["", f"What the pipeline saw when it planned. {picture.caption}", "", "![perception](perception.png)"]
    lines += ["", "Phase transitions (simulated s): " + ", ".join(f"{n} {t:.2f}" for t, n in outcome.events)]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return outcome


def _parts(scene: SceneConfig) -> str:
    """The scene's parts in words, swapped ones included."""
    who = (f"the giver's {scene.giver.hold.value} hold, {scene.giver.presentation.value}" if scene.giver is not None
           else "a receiver")
    return f"{scene.arm} arm, {scene.effector}, object {scene.object}, {who}"


def _perception_picture(policy: HandoverSpine) -> PerceptionPicture | None:
    """The picture of what the policy's strategy planned from (None: it never perceived, or it is
    not a spine). The dexterous strategy keeps its chosen grasp (`chosen`) apart from its snapshot."""
    from handoverkit.bench.perception_pictures import perception_picture

    snapshot = getattr(policy, "last_perception", None)
    if snapshot is None:
        return None
    return perception_picture(snapshot, policy.plan, decision=getattr(policy.strategy, "chosen", None))
