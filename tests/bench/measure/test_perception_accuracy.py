import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from handoverkit.bench.measure.perception_accuracy import (
    OBJECTS_3CM,
    Tally,
    accuracy_world,
    measure_perception_accuracy,
    view_side,
)
from handoverkit.core.errors import ConfigError

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "perception_accuracy.py"


def load_script():
    spec = importlib.util.spec_from_file_location("perception_accuracy_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return measure_perception_accuracy(frames=3, seed=0, segmenters=["model-free"],
                                       out=tmp_path_factory.mktemp("accuracy"), progress=False)


@pytest.mark.sim
def test_counts_and_per_frame_log(result):
    assert result.frames == 3 and 0 <= result.detected <= 3
    rows = [json.loads(line) for line in result.log_path.read_text().splitlines()]
    assert [r["frame"] for r in rows] == [0, 1, 2]
    assert [r["hold"] for r in rows] == ["pinch", "multi-finger", "open-palm"]  # the holds in turn
    for r in rows:
        assert r["object"] in OBJECTS_3CM and r["view"] in ("palm", "back") and "ok" in r["model-free"]
    assert sum(len(t.values.get("hand normal error (deg)", [])) for t in result.by_view.values()) == len(
        result.tally.values.get("hand normal error (deg)", []))


@pytest.mark.sim
def test_the_errors_are_in_range(result):
    values = result.tally.values
    assert values, "the chain produced nothing to compare on three frames"
    for key, v in values.items():
        assert all(isinstance(x, float) and np.isfinite(x) and x >= 0 for x in v), key
        if "precision" in key or "recall" in key:
            assert all(x <= 1 for x in v), key
        if key.endswith("(deg)"):
            assert all(x <= 90 for x in v), key


@pytest.mark.sim
def test_summary_lines(result):
    lines = result.summary_lines()
    assert lines[0] == (f"3 frames, camera kinect-v1; MediaPipe found the hand in {result.detected} "
                        f"({100 * result.detected / 3:.1f}%)")
    assert lines[1] == "hand (target: position within 1.5 cm, normal within 10 deg):"
    assert lines[2].startswith("  hand position error vs skin surface (cm)         median ")
    assert sum(line.startswith("  model-free   ") for line in lines) == 6
    assert lines[-1] == f"per-frame results: {result.log_path}"
    per_hold = lines[lines.index("per hold and side of the hand the camera sees (median):") + 1:-1]
    assert len(per_hold) == len(result.by_hold) + len(result.by_view)


def test_tally_medians():
    t = Tally()
    assert t.median("x") == "    n/a (n=0)"
    for v in (1.0, np.float32(2.0), 4):
        t.add("x", v)
    assert t.median("x") == "  2.000 (n=3)"


@pytest.mark.sim
def test_accuracy_worlds_are_seeded():
    a = accuracy_world(2, np.random.default_rng(5), "kinect-v1")
    b = accuracy_world(2, np.random.default_rng(5), "kinect-v1")
    try:
        assert a.scene.config == b.scene.config
        np.testing.assert_array_equal(a.camera_pose("probe").matrix, b.camera_pose("probe").matrix)
        frame, _ = a.render("probe", noise=False)
        assert view_side(a, frame) == "palm"  # an open palm is seen from the palm side
    finally:
        a.close()
        b.close()


def test_refuses_no_segmenter(tmp_path):
    with pytest.raises(ConfigError):
        measure_perception_accuracy(frames=1, segmenters=[], out=tmp_path)


@pytest.mark.sim
def test_the_script_passes_its_flags(result, monkeypatch, capsys):
    script = load_script()
    calls = []
    monkeypatch.setattr(script, "measure_perception_accuracy", lambda *a: calls.append(a) or result)
    assert script.main(["--frames", "200", "--segmenters", "model-free, learned", "--refine-hand", "--out", "x"]) == 0
    assert calls == [(200, 0, "kinect-v1", ["model-free", "learned"], "x", True)]
    assert capsys.readouterr().out == "\n".join(result.summary_lines()) + "\n"
