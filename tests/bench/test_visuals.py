"""The report pictures: titled panels with a depth colour bar, a timeline scaled to its data, and
an overlay with a key to its colours."""
from pathlib import Path

import numpy as np

from handoverkit.bench.demo import Recorder
from handoverkit.bench.visuals import depth_colorbar, depth_range, titled
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings


def test_a_panel_gets_a_title_strip_and_the_depth_panel_a_colour_bar():
    img = np.zeros((48, 64, 3), np.uint8)
    bar = depth_colorbar(64, 0.4, 2.9)
    out = titled(img, "colour", bar)
    assert out.shape == (22 + 48 + bar.shape[0], 64, 3) and out[:22].any() and bar.any()
    depth = np.linspace(0.5, 2.0, 100).reshape(10, 10)
    near, far = depth_range(depth)
    assert 0.5 <= near < far <= 2.0


def test_the_timeline_draws_the_limit_on_the_human_force_and_scales_the_robots_forces_to_them(tmp_path, monkeypatch):
    import matplotlib.axes

    rec = Recorder(out=tmp_path)
    rec.times_s = list(np.linspace(0, 5, 50))
    rec.human_force_n = [0.0] * 50
    rec.grip_force_n = list(np.linspace(0, 6, 50))
    rec.wrist_force_n = [5.0] * 50
    events = [(0.0, "perceive"), (0.05, "reach"), (2.0, "close"), (2.1, "lift"), (3.0, "wait_release")]
    outcome = EpisodeOutcome(episode_id="s/p/0", scene="s", policy="p", seed=0, status=EpisodeStatus.SUCCESS,
                             reason="ok", timings=Timings(), max_human_force_n=0.0, events=events)
    limits, texts = [], []
    set_ylim = matplotlib.axes.Axes.set_ylim
    monkeypatch.setattr(matplotlib.axes.Axes, "set_ylim",
                        lambda self, *a, **k: (limits.append(a[1]) if len(a) == 2 else None, set_ylim(self, *a, **k))[1])
    original = matplotlib.axes.Axes.text
    monkeypatch.setattr(matplotlib.axes.Axes, "text",
                        lambda self, *a, **k: (texts.append(a[2] if len(a) > 2 else ""), original(self, *a, **k))[1])
    rec.plot_timeline(tmp_path / "timeline.png", outcome, 140.0)
    assert Path(tmp_path / "timeline.png").stat().st_size > 1000
    # the force on the human against its 140 N limit; the robot's 6 N grip on its own scale, not flattened by it
    assert any(top >= 140.0 for top in limits) and any(top < 10.0 for top in limits)
    assert any("perceive / reach" in t for t in texts) and any("close / lift" in t for t in texts)


def test_the_overlay_has_a_key_to_its_colours():
    from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
    from handoverkit.core.geometry import Pose
    from handoverkit.perception.chain import ChainResult
    from handoverkit.perception.overlay import LEGEND, draw_overlay

    k = CameraIntrinsics(width_px=320, height_px=240, fx_px=300.0, fy_px=300.0, cx_px=160.0, cy_px=120.0)
    frame = RGBDFrame(rgb=np.zeros((240, 320, 3), np.uint8), depth_m=np.zeros((240, 320), np.float32),
                      intrinsics=k, T_world_camera=Pose(position_m=(0, 0, 0)))
    img = draw_overlay(frame, ChainResult(failure=("keypoints", "no hand")))
    key = img[240 - 14 * len(LEGEND) - 12:, :200]
    assert key.any() and len(LEGEND) >= 8
