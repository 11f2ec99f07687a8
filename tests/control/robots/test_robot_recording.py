"""Recording a robot's side of an episode and replaying the pipeline on it."""
import json

import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.replay import replay
from handoverkit.control.robots.recorded import RecordedRobot
from handoverkit.core.errors import SensorError
from handoverkit.sim.scenes import compose


@pytest.mark.episode
@pytest.mark.sim
def test_a_recorded_soft_episode_replays_to_the_same_boxes(tmp_path):
    spec = EpisodeSpec(scene_name="open-palm-golf-ball", scene=compose("open-palm-golf-ball"), seed=0, max_sim_s=4.0)
    run_episode(spec, POLICIES.get("soft-open-palm").build, record_dir=tmp_path / "rec")
    meta = json.loads((tmp_path / "rec" / "robot.json").read_text())
    assert meta["policy"] == "soft-open-palm" and meta["frames"] and meta["trace"]
    res = replay(tmp_path / "rec")
    assert res.equal, (res.first_difference, res.recorded[:2], res.replayed[:2])
    assert len(res.replayed) == len(res.recorded) >= 5


def test_a_folder_that_is_no_recording_is_refused_with_what_it_needs(tmp_path):
    with pytest.raises(SensorError, match="robot.json and periods.npz"):
        RecordedRobot(tmp_path)
    (tmp_path / "robot.json").write_text("{bad")
    (tmp_path / "periods.npz").write_bytes(b"")
    with pytest.raises(SensorError, match="cannot be read"):
        RecordedRobot(tmp_path)
