"""`giver from-video` on a video of the simulated giver (the simulator's own renders, whose true
motion is known), and the recorded giver in an episode."""
import json

import numpy as np
import pytest

from handoverkit.bench.giver_video import render_offer_video, straight_offer
from handoverkit.cli.main import main


@pytest.fixture(scope="module")
def offer_video(tmp_path_factory):
    motion = straight_offer(approach_m=0.2, rise_m=0.06, rest_s=0.6, approach_s=1.2, hold_s=1.6)
    path = tmp_path_factory.mktemp("video") / "offer.mp4"
    intrinsics = render_offer_video(motion, path, scene="open-palm-tennis-ball", fps=15.0, pitch_deg=35.0)
    return path, motion, intrinsics


@pytest.mark.sim
@pytest.mark.episode
def test_a_rendered_offer_is_recovered_and_replayed_in_an_episode(offer_video, tmp_path, capsys):
    video, truth, intrinsics = offer_video
    hfov = float(np.degrees(2 * np.arctan(intrinsics.width_px / (2 * intrinsics.fx_px))))
    out = tmp_path / "giver.json"
    assert main(["giver", "from-video", str(video), "--out", str(out), "--camera-pitch-deg", "35",
                 "--hfov-deg", f"{hfov:.3f}", "--max-travel-m", "0.5", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "frames with a hand" in printed and (tmp_path / "giver.png").is_file()
    doc = json.loads(out.read_text())
    frames = int(printed.split("/")[1].split()[0])
    assert int(printed.split("/")[0]) >= 0.9 * frames  # MediaPipe finds the rendered hand in nearly every frame
    clip = float(printed.split(" from ")[1].split(" s")[0])
    # the phases where the true motion has them (the video starts at the motion's 0 s), within 0.35 s
    assert clip + doc["approach_start_s"] == pytest.approx(truth.approach_start_s, abs=0.35)
    assert clip + doc["hold_start_s"] == pytest.approx(truth.hold_start_s, abs=0.35)
    # the hand came from behind and below its hold; depth from one camera is the weak axis: within a factor 2
    forward, left, up = doc["offsets_m"][0]
    assert -0.4 <= forward <= -0.1 and abs(left) < 0.03 and up < -0.01
    np.testing.assert_allclose(doc["offsets_m"][-1], [0, 0, 0], atol=0.01)

    runs = tmp_path / "ep"
    assert main(["episode", "pinch-banana", "--policy", "oracle-parallel-jaw", "--giver", str(out), "--episodes", "1",
                 "--out", str(runs)]) == 0
    outcome = json.loads((runs / "episodes.jsonl").read_text().splitlines()[0])
    assert outcome["episode_id"].startswith("pinch-banana+giver-offer/")  # named after the video
    assert outcome["status"] == "success"


@pytest.mark.parametrize("make, argv_extra, message", [
    (lambda d: d / "none.mp4", [], "no video file or folder of frames"),
    (lambda d: (d / "notes.mp4").write_text("not a video") and d / "notes.mp4", [], "not a video ffmpeg can read"),
    (lambda d: d, [], "a folder without frames"),
    (lambda d: (d / "f.png").write_bytes(b"") or d, [], "give its frame rate with --fps"),
    (lambda d: [(d / "f.png").write_bytes(b"not a png"), d][1], ["--fps", "15"], "is not a readable image"),
])
def test_bad_videos_are_one_line_errors(tmp_path, capsys, make, argv_extra, message):
    video = make(tmp_path)
    assert main(["giver", "from-video", str(video), "--out", str(tmp_path / "g.json"), "--quiet", *argv_extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_a_bad_giver_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "g.json"
    bad.write_text("{}")
    assert main(["episode", "pinch-banana", "--giver", str(bad), "--episodes", "1", "--out", str(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert "g.json" in err and len(err.splitlines()) == 1


def test_intrinsics_stated_for_another_size_are_scaled_to_the_frames(tmp_path):
    from handoverkit.cli.giver_cmd import _with_intrinsics

    k = tmp_path / "k.json"
    k.write_text(json.dumps({"fx": 600.0, "fy": 600.0, "cx": 639.5, "cy": 359.5, "width": 1280, "height": 720}))
    frames = iter([np.zeros((360, 640, 3), np.uint8)] * 2)
    kept, intrinsics = _with_intrinsics(frames, str(k))
    assert len(list(kept)) == 2  # the frame read to size them is kept
    assert (intrinsics.width_px, intrinsics.height_px, intrinsics.fx_px) == (640, 360, 300.0)
    assert (intrinsics.cx_px, intrinsics.cy_px) == (319.5, 179.5)
