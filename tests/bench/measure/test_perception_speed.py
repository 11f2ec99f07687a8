import importlib.util
from pathlib import Path

import pytest

from handoverkit.bench.measure.perception_speed import STAGES, TARGET_MS, PerceptionSpeed, measure_perception_speed
from handoverkit.core.errors import ConfigError

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "bench_perception.py"


def load_script():
    spec = importlib.util.spec_from_file_location("bench_perception_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def result():
    return measure_perception_speed(frames=2, segmenter="model-free", clip_frames=2)


@pytest.mark.sim
def test_single_images_are_one_frame_per_world():
    r = measure_perception_speed(frames=2, segmenter="model-free", clip_frames=1)
    assert r.frames == 2 and r.clip_frames == 1 and len(r.times_ms["total"]) == 2
    assert "(kinect-v1, single images)" in r.summary_lines()[0]


@pytest.mark.sim
def test_a_stream_times_as_many_frames_as_asked_across_clips():
    r = measure_perception_speed(frames=3, segmenter="model-free", clip_frames=2)  # two clips, one frame of the second
    assert r.frames == 3 and len(r.times_ms["keypoints"]) == 3


@pytest.mark.sim
def test_every_frame_is_timed(result):
    assert (result.frames, result.width_px, result.height_px) == (2, 640, 480)
    assert len(result.times_ms["keypoints"]) == len(result.times_ms["total"]) == 2
    for s in STAGES:
        assert len(result.times_ms[s]) <= 2 and all(isinstance(t, float) and t >= 0 for t in result.times_ms[s])
    assert 0 <= result.complete <= 2 and len(result.full_ms) == result.complete
    assert result.median_ms > 0 and result.cores >= 1


@pytest.mark.sim
def test_summary_lines(result):
    lines = result.summary_lines()
    assert lines[0].startswith(f"2 frames 640x480 (kinect-v1, clips of 2 frames at 30 Hz, MediaPipe tracking), "
                               f"segmenter model-free; {result.complete} ran to a box. ")
    assert lines[1].startswith("  keypoints      median ") and lines[1].endswith("(n=2)")
    med = result.median_ms
    assert lines[-1] == (f"whole chain: median {med:.1f} ms = {med / TARGET_MS:.2f}x a 30 Hz camera's 33.3 ms "
                         f"({1000 / med:.0f} Hz), over the frames that ran to a box")


def test_the_median_falls_back_to_every_frame_when_none_ran_to_a_box():
    r = PerceptionSpeed(frames=3, width_px=640, height_px=480, camera="kinect-v1", segmenter="model-free",
                        times_ms={s: [10.0, 30.0, 20.0] if s in ("keypoints", "total") else [] for s in STAGES})
    assert r.median_ms == 20.0
    assert r.summary_lines()[-1].startswith("whole chain: median 20.0 ms = 0.60x a 30 Hz camera's 33.3 ms (50 Hz)")


def test_refuses_no_frames_and_odd_clips():
    with pytest.raises(ConfigError):
        measure_perception_speed(frames=0)
    with pytest.raises(ConfigError, match="clip_frames"):
        measure_perception_speed(frames=2, clip_frames=0)


@pytest.mark.sim
def test_the_script_passes_its_flags(result, monkeypatch, capsys):
    script = load_script()
    calls = []
    monkeypatch.setattr(script, "measure_perception_speed", lambda *a: calls.append(a) or result)
    assert script.main(["--frames", "100", "--segmenter", "learned"]) == 0
    assert calls == [(100, "learned", "kinect-v1", 1, 1, 10)]
    assert script.main(["--frames", "3", "--model-complexity", "0", "--clip-frames", "1"]) == 0
    assert calls[-1] == (3, "model-free", "kinect-v1", 1, 0, 1)
    assert capsys.readouterr().out == ("\n".join(result.summary_lines()) + "\n") * 2
