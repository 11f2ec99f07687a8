"""The issue's done-when: bags written by rosbags (ROS 2 .db3 and .mcap, ROS 1 .bag) with Image,
CompressedImage, CameraInfo, JointState, WrenchStamped, LaserScan and TFMessage, made of the
simulator's renders, replay through the soft and parallel-jaw pipelines' perception to a plan,
with a report; and what the pipeline read replays again from the recording it leaves."""
import json

import pytest
from rosbag_writer import SCENES, render_scene, scene_bag, scene_topics

from handoverkit.bench.bag_replay import replay_bag
from handoverkit.bench.bag_report import write_bag_report
from handoverkit.core.errors import ConfigError
from handoverkit.sensors.bag_stream import BagCamera, BagTopics


@pytest.fixture(scope="module")
def renders():
    return {scene: render_scene(scene, cameras) for scene, cameras in SCENES.items()}


@pytest.mark.sim
@pytest.mark.parametrize("kind, colour, depth", [("db3", "rgb8", "16UC1"), ("ros1", "jpeg", "32FC1")])
def test_a_bag_replays_through_the_soft_pipelines_perception_to_a_plan(renders, tmp_path, kind, colour, depth):
    frames, q = renders["open-palm-tennis-ball"]
    bag = scene_bag(tmp_path, kind, frames, q, colour, depth)
    res = replay_bag(bag, scene_topics(frames, colour, depth), policy="soft-open-palm", record_dir=tmp_path / "rec")
    assert res.plan is not None, res.why_not
    boxes = [d for _, d in res.decisions if "box_center_m" in d]
    assert len(boxes) >= 10  # the stable-box trigger: a box in every frame until it held still
    # the tennis ball (6.5 cm) on the giver's palm, in the base frame
    assert 0.045 < max(boxes[-1]["box_extent_m"]) < 0.09
    assert res.plan.object_center_m[2] > 0.1 and res.plan_s < res.end_s
    assert "reach" in [name for _, name in res.events]  # the spine went on from the plan
    report = write_bag_report(res, tmp_path / "report")
    text = report.read_text()
    assert "nearest earlier message" in text and "Planned at" in text and "(perception_at_plan.png)" in text
    assert (tmp_path / "report" / "camera_palm-kinect.png").stat().st_size > 1000
    assert json.loads((tmp_path / "report" / "replay.json").read_text())["plan"] is not None
    if kind == "db3":  # what it read is a robot recording: replayed from it, the same decisions
        from handoverkit.bench.replay import replay

        again = replay(tmp_path / "rec")
        assert again.equal and len(again.recorded) == len(res.decisions)


@pytest.mark.sim
def test_a_bag_replays_through_the_parallel_jaw_pipelines_perception_to_a_plan(renders, tmp_path):
    frames, q = renders["pinch-banana"]
    bag = scene_bag(tmp_path, "mcap", frames, q, "png", "png", n=6)
    res = replay_bag(bag, scene_topics(frames, "png", "png"), policy="fed-hanet-mv")
    assert res.plan is not None, res.why_not
    views = [d for _, d in res.decisions if "psi_deg" in d and "candidates" in d]
    assert len(views) == 5 and all(v["valid_px"] > 1000 for v in views)  # the fused cloud seen from 5 directions
    grasp = next(d for _, d in res.decisions if "grasp_m" in d)
    assert 0.3 < grasp["grasp_m"][0] < 0.8 and grasp["grasp_m"][2] > 0.1  # in front of the arm, above the table
    report = write_bag_report(res, tmp_path / "report")
    assert "Planned at" in report.read_text() and (tmp_path / "report" / "camera_side.png").is_file()


@pytest.mark.sim
def test_a_pipeline_missing_its_camera_or_hand_is_a_one_line_error(renders, tmp_path):
    frames, q = renders["open-palm-tennis-ball"]
    bag = scene_bag(tmp_path, "db3", frames, q, n=2)
    topics = BagTopics(cameras=(BagCamera(name="top", topic="/palm-kinect/color/image_raw"),))
    with pytest.raises(ConfigError, match=r"soft-open-palm cannot start on this bag: the robot has none of the cameras "
                                          r"palm-kinect, side \(it has: top\).*this bag's: top") as e:
        replay_bag(bag, topics, policy="soft-open-palm")
    assert "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="reads the simulator's ground truth"):
        replay_bag(bag, topics, policy="oracle-parallel-jaw")
