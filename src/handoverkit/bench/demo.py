"""The main job: one simulated handover, end to end, recorded into a report folder."""
from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.report import format_markdown, summarize
from handoverkit.bench.visuals import (
    colorize_depth,
    colorize_entities,
    depth_colorbar,
    depth_range,
    save_png,
    side_by_side,
    titled,
)
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, append_outcome
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld, instance_mask

VIDEO_FPS = 20


@dataclass
class Recorder:
    """Collects video frames, forces and snapshots while an episode runs."""

    out: Path
    video_camera: str = "overview"
    snapshot_camera: str = "front"
    frames: list = field(default_factory=list)
    times_s: list = field(default_factory=list)
    human_force_n: list = field(default_factory=list)
    grip_force_n: list = field(default_factory=list)
    wrist_force_n: list = field(default_factory=list)
    phases_seen: set = field(default_factory=set)
    phase_source: Callable[[], str] = lambda: "running"
    _next_frame_s: float = 0.0
    # the snapshots' sensor noise: drawn from the world's generator, it would change the episode
    _rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(12345))

    def __call__(self, world: SimWorld) -> None:
        t = world.time_s
        self.times_s.append(t)
        self.human_force_n.append(world.human_contact_force_n())
        self.grip_force_n.append(world.grasp_contacts()[1])
        self.wrist_force_n.append(float(np.linalg.norm(world.data.sensor("wrist_force").data)))
        if t >= self._next_frame_s:
            self.frames.append(world.render_rgb(self.video_camera))
            self._next_frame_s += 1.0 / VIDEO_FPS
        phase = self.phase_source()
        if phase not in self.phases_seen:
            self.phases_seen.add(phase)
            self.snapshot(world, f"{len(self.phases_seen):02d}_{phase}")

    def snapshot(self, world: SimWorld, tag: str) -> None:
        frame, seg = world.render(self.snapshot_camera, noise=True, segmentation=True, rng=self._rng)
        mask = instance_mask(world, seg)
        near, far = depth_range(frame.depth_m)
        w = frame.rgb.shape[1]
        save_png(self.out / "images" / f"{tag}.png", side_by_side(
            titled(frame.rgb, f"{self.snapshot_camera} camera, colour ({tag[3:]})"),
            titled(colorize_depth(frame.depth_m, near, far), "simulated depth with sensor noise", depth_colorbar(w, near, far)),
            titled(colorize_entities(mask), "ground-truth segmentation (for the report only)")))

    def write_video(self, path: Path) -> None:
        import imageio.v2 as imageio

        with imageio.get_writer(path, fps=VIDEO_FPS, codec="libx264", quality=7, macro_block_size=8) as w:
            for f in self.frames:
                w.append_data(f)  # type: ignore[attr-defined]  # a v2 Writer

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
             rerun_path: Path | str | None = None) -> EpisodeOutcome:
    """Run one episode with recording and write its report folder; with `rerun_path`, also a rerun
    recording of it (bench/rerun_log.py, the viewer extra)."""
    out.mkdir(parents=True, exist_ok=True)
    make_policy = POLICIES.get(policy)
    spec = EpisodeSpec(scene_name=scene_name, scene=SCENES.get(scene_name), seed=seed)
    holder: dict = {}

    def make_and_keep():
        holder["policy"] = make_policy()
        return holder["policy"]

    names = [c.name for c in spec.scene.cameras]
    if not names:
        raise ConfigError(f"scene {scene_name!r} has no camera to record the demo with")
    # a scene of its own (the dexterous one has only its two handover cameras) records with what it has
    recorder = Recorder(out=out, phase_source=lambda: holder["policy"].report.phase,
                        video_camera="overview" if "overview" in names else names[0],
                        snapshot_camera="front" if "front" in names else names[-1])
    if rerun_path is None:
        outcome = run_episode(spec, make_and_keep, on_step=recorder)
    else:
        from handoverkit.bench.rerun_log import EpisodeRerun, RerunLogger

        with RerunLogger(rerun_path, name=f"demo {scene_name}/{policy}/{seed}") as rerun:
            hook = EpisodeRerun(rerun, lambda: holder.get("policy"))

            def both(world: SimWorld) -> None:
                recorder(world)
                hook(world)

            outcome = run_episode(spec, make_and_keep, on_step=both)
            rerun.log_outcome(outcome)
    append_outcome(out / "episodes.jsonl", outcome)
    (out / "outcome.json").write_text(json.dumps(json.loads(outcome.to_json()), indent=2))
    recorder.write_video(out / "episode.mp4")
    recorder.plot_timeline(out / "timeline.png", outcome, spec.scene.contact_force_limit_n)
    from handoverkit.perception.chain import ChainResult

    perception = holder["policy"].last_perception
    # the soft pipelines keep (frame, chain result): what they saw when they planned; others keep their own
    if perception is not None and len(perception) == 2 and isinstance(perception[1], ChainResult):
        from handoverkit.perception.overlay import draw_overlay

        save_png(out / "perception_overlay.png", draw_overlay(*perception))
    else:
        perception = None
    images = sorted(p.name for p in (out / "images").glob("*.png"))
    lines = [f"# Handover report: {scene_name}", "",
             f"Policy `{policy}`, seed {seed}: **{outcome.status.value}** ({outcome.reason}).", "",
             format_markdown(summarize([outcome])), "",
             f"Simulated {outcome.timings.sim_time_s:.1f} s in {outcome.timings.total_s:.1f} s of wall time (the "
             "video and the per-phase images are rendered on the way; `handoverkit episode` runs the same "
             "episode, with the same outcome, without them); "
             f"largest contact force on the human {outcome.max_human_force_n:.1f} N "
             f"(limit {spec.scene.contact_force_limit_n:.0f} N).", "",
             "Video: [episode.mp4](episode.mp4)", "", "![timeline](timeline.png)", "",
             f"The {recorder.snapshot_camera} camera (colour, simulated depth with sensor noise, ground-truth "
             "segmentation) at each phase:", ""]
    lines += [f"![{name}](images/{name})" for name in images]
    if perception is not None:
        lines += ["", f"What the pipeline saw when it planned ({perception[0].camera_name} camera: keypoints, hand "
                  "frame, cube region, object mask and points, box):", "", "![perception](perception_overlay.png)"]
    lines += ["", "Phase transitions (simulated s): " + ", ".join(f"{n} {t:.2f}" for t, n in outcome.events)]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return outcome
