"""The main job: one simulated handover, end to end, recorded into a report folder."""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handoverkit.bench.episode import EpisodeSpec
from handoverkit.bench.painter import VIDEO_FPS, Painter, start_painter
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.recordings import check_recordings, open_recordings
from handoverkit.bench.report import format_markdown, summarize
from handoverkit.bench.visuals import save_png
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, append_outcome
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld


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
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(10, 4.2))
        ax.plot(self.times_s, self.human_force_n, label="contact force on the human", color="#c62828")
        ax.plot(self.times_s, self.grip_force_n, label="grip force on the object", color="#2e7d32")
        ax.plot(self.times_s, self.wrist_force_n, label="wrist F/T |force|", color="#555", lw=0.8)
        # Scaled to the data, so that forces of a few newtons are not flattened by a 140 N limit.
        peak = max([1.0, *self.human_force_n, *self.grip_force_n, *self.wrist_force_n])
        top = 1.35 * peak
        ax.set_ylim(0, top)
        if limit_n <= top:
            ax.axhline(limit_n, ls="--", color="#c62828", lw=0.8, label=f"limit {limit_n:.0f} N")
        else:
            ax.text(0.995, 0.97, f"force limit on the human: {limit_n:.0f} N (above this scale)",
                    transform=ax.transAxes, ha="right", va="top", fontsize=7, color="#c62828")
        # Events closer than 0.2 s share a label; labels step down in three rows so they do not overlap.
        merged: list[tuple[float, list[str]]] = []
        for t, name in outcome.events:
            if merged and t - merged[-1][0] < 0.2:
                merged[-1][1].append(name)
            else:
                merged.append((t, [name]))
        for k, (t, names) in enumerate(merged):
            ax.axvline(t, color="#888", lw=0.6)
            ax.text(t, top * (0.97 - 0.2 * (k % 3)), " " + " / ".join(names)[:48], rotation=90, va="top", fontsize=6.5)
        ax.set_xlabel("simulated time (s)")
        ax.set_ylabel("force (N)")
        ax.set_title(f"{outcome.scene}: {outcome.status.value}")
        ax.legend(fontsize=7, loc="upper left")
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)


def run_demo(out: Path, scene_name: str = "open-palm-tennis-ball", policy: str = "soft-open-palm", seed: int = 0,
             rerun_path: Path | str | None = None, paint_apart: bool = True,
             overrides: tuple[str, ...] = (), mcap_path: Path | str | None = None) -> EpisodeOutcome:
    """Run one episode with recording and write its report folder; with `rerun_path`, also a rerun
    recording of it (bench/rerun_log.py, the viewer extra), with `mcap_path` a ROS 2 MCAP one
    (bench/mcap_log.py). `paint_apart` renders the video and the
    snapshots in a second process (the same pictures; False renders them in this one).
    `overrides`: FIELD=VALUE changes of the policy's config, as `episode --set` takes them."""
    t_start = time.perf_counter()
    entry = POLICIES.get(policy)
    entry.build(overrides=overrides).close()  # bad values fail before anything is written
    paths = {f: p for f, p in (("rerun", rerun_path), ("mcap", mcap_path)) if p is not None}
    check_recordings(paths)  # so do unwritable recording paths
    out.mkdir(parents=True, exist_ok=True)

    def make_policy():
        return entry.build(overrides=overrides)
    spec = EpisodeSpec(scene_name=scene_name, scene=SCENES.get(scene_name), seed=seed)
    holder: dict = {}

    def make_and_keep():
        holder["policy"] = make_policy()
        return holder["policy"]

    names = [c.name for c in spec.scene.cameras]
    if not names:
        raise ConfigError(f"scene {scene_name!r} has no camera to record the demo with")
    # a scene of its own (the dexterous one has only its two handover cameras) records with what it has
    cameras = ("overview" if "overview" in names else names[0], "front" if "front" in names else names[-1])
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
        perception = holder["policy"].last_perception
        if perception is not None and perception.chain is not None:  # the soft pipelines' hand and box
            from handoverkit.perception.overlay import draw_overlay

            save_png(out / "perception_overlay.png", draw_overlay(perception.frame, perception.chain))
        else:
            perception = None
    finally:
        painter.close()
    images = sorted(p.name for p in (out / "images").glob("*.png"))
    lines = [f"# Handover report: {scene_name}", "",
             f"Policy `{policy}`, seed {seed}: **{outcome.status.value}** ({outcome.reason}).", "",
             format_markdown(summarize([outcome])), "",
             f"Simulated {outcome.timings.sim_time_s:.1f} s in {outcome.timings.total_s:.1f} s of wall time; the "
             f"report with its video and images was complete {time.perf_counter() - t_start:.1f} s after the start "
             "(they are rendered beside the episode, in a second process; `handoverkit episode` runs the same "
             "episode, with the same outcome, without them); "
             f"largest contact force on the human {outcome.max_human_force_n:.1f} N "
             f"(limit {spec.scene.contact_force_limit_n:.0f} N).", "",
             "Video: [episode.mp4](episode.mp4)", "", "![timeline](timeline.png)", "",
             f"The {cameras[1]} camera (colour, simulated depth with sensor noise, ground-truth "
             "segmentation) at each phase:", ""]
    lines += [f"![{name}](images/{name})" for name in images]
    if perception is not None:
        lines += ["", f"What the pipeline saw when it planned ({perception.frame.camera_name} camera: keypoints, hand "
                  "frame, cube region, object mask and points, box):", "", "![perception](perception_overlay.png)"]
    lines += ["", "Phase transitions (simulated s): " + ", ".join(f"{n} {t:.2f}" for t, n in outcome.events)]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return outcome
