import json

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.core.giver_motion import GiverMotion, giver_axes_world, load_giver_motion, save_giver_motion


def _motion(**kw):
    args = dict(times_s=(0.0, 1.0, 2.0), offsets_m=((-0.2, 0.0, -0.1), (-0.1, 0.02, -0.05), (0.0, 0.0, 0.0)),
                approach_start_s=0.0, hold_start_s=2.0, source="clip.mp4")
    return GiverMotion(**{**args, **kw})


def test_offsets_interpolate_and_hold_after_the_end():
    m = _motion()
    np.testing.assert_allclose(m.offset_m(0.5), [-0.15, 0.01, -0.075])
    np.testing.assert_allclose(m.offset_m(9.0), [0.0, 0.0, 0.0])
    assert m.duration_s == 2.0


def test_round_trip(tmp_path):
    m = _motion()
    path = save_giver_motion(m, tmp_path / "g.json")
    assert load_giver_motion(path) == m


@pytest.mark.parametrize("change, message", [
    (dict(times_s=(0.0,), offsets_m=((0, 0, 0),)), "at least 2 samples"),
    (dict(times_s=(0.0, 2.0, 1.0)), "start at 0 s and increase"),
    (dict(times_s=(0.5, 1.0, 2.0)), "start at 0 s"),
    (dict(offsets_m=((0, 0, 0), (0, 0, 0))), "one (forward, left, up) offset per time"),
    (dict(offsets_m=((np.nan, 0, 0), (0, 0, 0), (0, 0, 0))), "finite"),
    (dict(offsets_m=((-0.9, 0, 0), (0, 0, 0), (0, 0, 0))), "at most 0.6 m"),
    (dict(approach_start_s=1.5, hold_start_s=1.0), "approach_start_s"),
])
def test_bad_motions_are_refused_with_the_reason(change, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        _motion(**change)


@pytest.mark.parametrize("content, message", [
    ("{", "not valid JSON"),
    (json.dumps({"format": "other"}), "expected 'handoverkit-giver-motion/1'"),
    (json.dumps({"format": "handoverkit-giver-motion/1", "times_s": [0, 1]}), "needs 'offsets_m'"),
    (json.dumps({"format": "handoverkit-giver-motion/1", "times_s": [0, 1], "offsets_m": [[0, 0], [0, 0]],
                 "approach_start_s": 0, "hold_start_s": 0}), "offset per time"),
])
def test_bad_files_name_the_file(tmp_path, content, message):
    path = tmp_path / "g.json"
    path.write_text(content)
    with pytest.raises(ConfigError, match=message) as err:
        load_giver_motion(path)
    assert "g.json" in str(err.value)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match="missing giver motion file"):
        load_giver_motion(tmp_path / "none.json")


def test_the_giver_frame_in_the_world():
    frontal = giver_axes_world(np.pi)  # faces -x: forward -x, left -y
    np.testing.assert_allclose(frontal @ [1, 0, 0], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(frontal @ [0, 1, 0], [0, -1, 0], atol=1e-12)
    lateral = giver_axes_world(-np.pi / 2)  # at the robot's left, faces -y: left is +x
    np.testing.assert_allclose(lateral @ [1, 0, 0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(lateral @ [0, 1, 0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(lateral @ [0, 0, 1], [0, 0, 1], atol=1e-12)
