"""`--mcap FILE.mcap` writes ROS 2 messages that read back with `rosbags` as docs/viewer.md lists them."""
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability

from handoverkit.bench.mcap_log import (
    EVENTS,
    GIVER_HAND,
    GRASP,
    JOINT_STATES,
    PERCEIVED_HAND,
    PERCEIVED_OBJECT,
    SCAN,
    TF,
    TF_STATIC,
    WRENCH,
    McapLogger,
    McapRobot,
    camera_topics,
    check_mcap_path,
)
from handoverkit.bench.ros_messages import seconds
from handoverkit.cli.main import main
from handoverkit.control.robots.fake import FakeRobot
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sim.scenes import SCENES

SCENE = "open-palm-golf-ball"
SIM_S = 1.0  # the soft pipeline perceives and plans within it (it plans at about 0.65 s)
ROBOT_TOPICS = {TF_STATIC, TF, JOINT_STATES, WRENCH}


class Bag:
    """Every message of an MCAP file, deserialised, by topic, with its log time (s)."""

    def __init__(self, path: Path) -> None:
        self.messages: dict[str, list[tuple[float, object]]] = defaultdict(list)
        self.types: dict[str, str] = {}
        with AnyReader([path]) as reader:
            self.qos = {c.topic: getattr(c.ext, "offered_qos_profiles", []) for c in reader.connections}
            for conn, t_ns, raw in reader.messages():
                self.types[conn.topic] = conn.msgtype
                self.messages[conn.topic].append((t_ns / 1e9, reader.deserialize(raw, conn.msgtype)))

    def topics(self) -> set[str]:
        return set(self.messages)

    def msgs(self, topic: str) -> list:
        assert topic in self.messages, f"{topic} missing; have {sorted(self.messages)}"
        return [m for _, m in self.messages[topic]]

    def transforms(self, topic: str = TF) -> dict[str, list]:
        """child frame -> its transforms, in order (all of them from the world)."""
        out: dict[str, list] = defaultdict(list)
        for msg in self.msgs(topic):
            for tr in msg.transforms:
                assert tr.header.frame_id == "world"
                out[tr.child_frame_id].append(tr)
        return out

    def check_times(self) -> None:
        """Log times never go back on a topic, and a stamped message is logged at its stamp."""
        for topic, entries in self.messages.items():
            times = [t for t, _ in entries]
            assert times == sorted(times), topic
            for t, msg in entries:
                stamps = [h.stamp for h in _headers(msg)]
                assert all(abs(seconds(s) - t) < 1e-6 for s in stamps), (topic, t, [seconds(s) for s in stamps])


def _headers(msg) -> list:
    if hasattr(msg, "header"):
        return [msg.header]
    return [m.header for m in getattr(msg, "transforms", getattr(msg, "markers", []))]


def _jpeg(msg) -> np.ndarray:
    assert msg.format == "jpeg"
    return cv2.cvtColor(cv2.imdecode(np.asarray(msg.data, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def _depth_m(msg) -> np.ndarray:
    assert msg.encoding == "16UC1" and msg.step == 2 * msg.width and not msg.is_bigendian
    return np.frombuffer(np.asarray(msg.data, np.uint8).tobytes(), "<u2").reshape(msg.height, msg.width) / 1000.0


# ---- a fake robot: every message type, checked value by value, without MuJoCo ----------------------------------------
K = CameraIntrinsics(width_px=64, height_px=48, fx_px=60.0, fy_px=61.0, cx_px=31.5, cy_px=23.5)
CAMERA_POSE = Pose(position_m=(1.0, 0.2, 1.1), quat_wxyz=(0.5, -0.5, 0.5, -0.5))


class FakeCamera:
    name = "front"

    def __init__(self, robot: FakeRobot) -> None:
        self.robot = robot

    def read(self) -> RGBDFrame:
        ramp = np.linspace(0, 255, K.width_px, dtype=np.uint8)
        rgb = np.stack([np.tile(ramp, (K.height_px, 1))] * 3, axis=-1)
        depth = np.full((K.height_px, K.width_px), 0.75, np.float32)
        depth[:, :8] = 0.0  # no reading
        depth[0, 8] = np.nan
        return RGBDFrame(rgb=rgb, depth_m=depth, intrinsics=K, T_world_camera=CAMERA_POSE,
                         timestamp_s=self.robot.time_s, camera_name=self.name)

    def close(self) -> None:
        pass


@pytest.fixture(scope="module")
def fake_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("mcap_fake") / "fake.mcap"
    inner = FakeRobot(base_position_m=(0.0, 0.0, 0.75))
    inner._cameras = {"front": FakeCamera(inner)}
    inner.wrist_force = (0.0, 0.0, -4.0)
    with McapLogger(path, name="fake") as log:
        robot = McapRobot(inner, log)
        robot.set_wrist_tare(np.array([0.0, 0.0, -1.0]))
        for k in range(100):  # 0.2 s of 2 ms periods
            if k % 25 == 0:
                robot.camera("front").read()
            robot.track_tool(Pose(position_m=(0.4, 0.001 * k, 0.4), quat_wxyz=(0.0, 1.0, 0.0, 0.0)))
            robot.tick()
        log.log_scan(LaserScan(angles_rad=np.linspace(-1.0, 1.0, 5), ranges_m=np.array([1.0, np.inf, 2.0, 2.5, 3.0]),
                               T_world_scanner=Pose(position_m=(0.0, 0.0, 0.3)), timestamp_s=robot.time_s))
        log.log_grasp(robot.time_s, Pose(position_m=(0.5, 0.1, 1.0), quat_wxyz=(0.0, 1.0, 0.0, 0.0)))
        log.log_event(robot.time_s, "phase reach")
    return Bag(path)


def test_a_robots_recording_has_every_topic_stamped_at_its_log_time(fake_bag):
    front = camera_topics("front")
    assert fake_bag.topics() == ROBOT_TOPICS | set(front.values()) | {SCAN, GRASP, EVENTS}
    assert fake_bag.types[JOINT_STATES] == "sensor_msgs/msg/JointState"
    assert fake_bag.types[front["color"]] == "sensor_msgs/msg/CompressedImage"
    assert fake_bag.types[GRASP] == "visualization_msgs/msg/MarkerArray"
    fake_bag.check_times()
    assert len(fake_bag.msgs(JOINT_STATES)) == 11  # every 20 ms of 0.2 s, and at the start
    assert len(fake_bag.msgs(front["color"])) == len(fake_bag.msgs(front["depth_info"])) == 4
    assert fake_bag.msgs(EVENTS)[-1].data == "phase reach"


def test_joints_tool_and_wrench_are_the_robots_readings(fake_bag):
    js = fake_bag.msgs(JOINT_STATES)[-1]
    assert js.name == [f"joint_{k}" for k in range(1, 8)] + ["jaw_width"]
    assert np.allclose(js.position[:7], FakeRobot().joint_positions_rad()) and np.isclose(js.position[7], 0.08)
    static = fake_bag.transforms(TF_STATIC)
    assert list(static) == ["base"] and static["base"][0].transform.translation.z == pytest.approx(0.75)
    assert fake_bag.qos[TF_STATIC][0].durability is QosDurability.TRANSIENT_LOCAL  # latched, as tf2 publishes it
    tool = fake_bag.transforms()["tool"]
    assert len(tool) == 11 and tool[-1].transform.translation.y == pytest.approx(0.099)
    q = tool[-1].transform.rotation
    assert (q.x, q.y, q.z, q.w) == pytest.approx((1.0, 0.0, 0.0, 0.0))  # (x, y, z, w): (w, x, y, z) = (0, 1, 0, 0)
    w = fake_bag.msgs(WRENCH)[-1]
    assert w.header.frame_id == "world" and w.wrench.force.z == pytest.approx(-3.0)  # tared, as the pipeline reads it


def test_camera_frames_read_back_as_images_with_their_intrinsics_and_pose(fake_bag):
    front = camera_topics("front")
    image = _jpeg(fake_bag.msgs(front["color"])[0])
    assert image.shape == (48, 64, 3) and np.abs(image.astype(int) - FakeCamera(FakeRobot()).read().rgb).mean() < 3
    depth = _depth_m(fake_bag.msgs(front["depth"])[0])
    assert depth.shape == (48, 64) and np.all(depth[:, :8] == 0) and depth[0, 8] == 0 and np.allclose(depth[1:, 8:], 0.75)
    info = fake_bag.msgs(front["color_info"])[0]
    assert (info.width, info.height) == (64, 48) and info.header.frame_id == "front_optical_frame"
    assert np.allclose(np.asarray(info.k).reshape(3, 3), K.matrix) and np.allclose(info.d, 0)
    cam = fake_bag.transforms()["front_optical_frame"]
    assert len(cam) == 4
    r = cam[0].transform.rotation
    assert (r.w, r.x, r.y, r.z) == pytest.approx(CAMERA_POSE.quat_wxyz)


def test_a_laser_scan_and_the_grasp_marker(fake_bag):
    scan = fake_bag.msgs(SCAN)[0]
    assert scan.angle_min == pytest.approx(-1.0) and scan.angle_increment == pytest.approx(0.5)
    assert np.isinf(scan.ranges[1]) and scan.ranges[4] == pytest.approx(3.0) and scan.header.frame_id == "laser"
    arrow, axes, label = fake_bag.msgs(GRASP)[0].markers
    tip = arrow.points[1]
    assert (tip.x, tip.y, tip.z) == pytest.approx((0.5, 0.1, 1.0))  # the arrow ends at the pregrasp's tool centre point
    tail = arrow.points[0]
    assert tail.z == pytest.approx(1.08)  # along the approach (tool z points down)
    assert len(axes.points) == 6 and len(axes.colors) == 6 and label.text == "planned pregrasp"


def test_the_file_is_complete_after_an_error_and_the_folder_is_gone(tmp_path):
    path = tmp_path / "crash.mcap"
    with pytest.raises(RuntimeError), McapLogger(path) as log:
        log.log_event(0.1, "started")
        raise RuntimeError("the episode crashed")
    assert [m.data for m in Bag(path).msgs(EVENTS)] == ["started"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["crash.mcap"]


@pytest.mark.parametrize("name, why", [("missing/x.mcap", "the folder .*missing does not exist"),
                                       ("x.bag", "must end in .mcap"), ("dir.mcap", "it is a folder")])
def test_a_bad_path_is_one_line_naming_what_is_wrong(tmp_path, name, why):
    (tmp_path / "dir.mcap").mkdir()
    with pytest.raises(ConfigError, match=why):
        check_mcap_path(tmp_path / name)


def test_a_folder_without_write_permission_is_refused(tmp_path, monkeypatch):
    import handoverkit.bench.mcap_log as mcap_log

    monkeypatch.setattr(mcap_log.os, "access", lambda path, mode: False)  # root may write anywhere: pretend
    with pytest.raises(ConfigError, match="no permission to write in"):
        check_mcap_path(tmp_path / "x.mcap")


def test_the_commands_refuse_a_bad_path_before_running(tmp_path, capsys):
    bad = str(tmp_path / "nowhere" / "ep.mcap")
    assert main(["episode", SCENE, "--policy", "soft-open-palm", "--episodes", "1", "--out", str(tmp_path),
                 "--mcap", bad]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "does not exist (make it first)" in err
    assert not (tmp_path / "episodes.jsonl").exists()
    assert main(["demo", "--out", str(tmp_path / "demo"), "--mcap", bad]) == 2
    assert "does not exist" in capsys.readouterr().err and not (tmp_path / "demo").exists()
    assert main(["episode", SCENE, "--policy", "soft-open-palm", "--episodes", "2", "--jobs", "2", "--out", str(tmp_path),
                 "--mcap", str(tmp_path / "x.mcap")]) == 2
    assert "--mcap record the episodes in this process" in capsys.readouterr().err


# ---- a simulated episode, and its replay -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    out = tmp_path_factory.mktemp("mcap_episode")
    assert main(["episode", SCENE, "--policy", "soft-open-palm", "--episodes", "1", "--max-sim-s", str(SIM_S),
                 "--out", str(out), "--record", str(out / "rec"), "--mcap", str(out / "episode.mcap")]) == 0
    recording = next((out / "rec").iterdir())
    assert main(["replay", str(recording), "--mcap", str(out / "replay.mcap")]) == 0
    return Bag(out / "episode.mcap"), Bag(out / "replay.mcap"), out


@pytest.mark.episode
@pytest.mark.sim
def test_an_episode_has_every_topic_with_sane_content(episode):
    bag, _, _ = episode
    palm, overview = camera_topics("palm-kinect"), camera_topics("overview")
    assert bag.topics() == (ROBOT_TOPICS | set(palm.values()) | {overview["color"], overview["color_info"]}
                            | {EVENTS, GRASP, GIVER_HAND, PERCEIVED_HAND, PERCEIVED_OBJECT})
    bag.check_times()
    times = [t for entries in bag.messages.values() for t, _ in entries]
    assert min(times) >= 0 and SIM_S - 0.01 < max(times) < SIM_S + 0.05
    assert len(bag.msgs(JOINT_STATES)) == pytest.approx(SIM_S / 0.02 + 1, abs=2)
    assert 5 <= len(bag.msgs(overview["color"])) <= 6  # every 0.2 s
    assert set(bag.transforms()) == {"tool", "palm-kinect_optical_frame", "overview_optical_frame"}
    for topics in (palm, overview):
        image, info = bag.msgs(topics["color"])[-1], bag.msgs(topics["color_info"])[-1]
        assert _jpeg(image).shape == (info.height, info.width, 3) and image.header.frame_id == info.header.frame_id
    depth = _depth_m(bag.msgs(palm["depth"])[-1])
    assert depth.shape == (bag.msgs(palm["depth_info"])[-1].height, bag.msgs(palm["depth_info"])[-1].width)
    assert 0.2 < np.median(depth[depth > 0]) < 2.0 and (depth > 0).mean() > 0.5
    js = bag.msgs(JOINT_STATES)[-1]
    assert js.name[:7] == [f"joint_{k}" for k in range(1, 8)] and len(js.name) > 7 and np.all(np.isfinite(js.position))
    events = [m.data for m in bag.msgs(EVENTS)]
    assert events[0] == "phase perceive" and "phase reach" in events and "timeout" in events[-1]


@pytest.mark.episode
@pytest.mark.sim
def test_the_hands_box_and_grasp_are_where_the_ball_is_offered(episode):
    bag, _, _ = episode
    offered = np.array(SCENES.get(SCENE).giver.object_position_m)
    giver = bag.msgs(GIVER_HAND)[-1].markers
    kps = np.array([(p.x, p.y, p.z) for p in giver[0].points])
    assert kps.shape == (21, 3) and len(giver[1].points) == 42 and np.linalg.norm(kps.mean(axis=0) - offered) < 0.2
    perceived = np.array([(p.x, p.y, p.z) for p in bag.msgs(PERCEIVED_HAND)[-1].markers[0].points])
    assert len(perceived) > 10 and np.linalg.norm(perceived.mean(axis=0) - kps.mean(axis=0)) < 0.05
    box = bag.msgs(PERCEIVED_OBJECT)[-1].markers[0]
    center = np.array([box.pose.position.x, box.pose.position.y, box.pose.position.z])
    assert np.linalg.norm(center - offered) < 0.12 and 0.004 < box.scale.x < 0.2  # a golf ball, ~4.3 cm across
    tip = bag.msgs(GRASP)[0].markers[0].points[1]
    assert np.linalg.norm(np.array([tip.x, tip.y, tip.z]) - center) < 0.25


@pytest.mark.episode
@pytest.mark.sim
def test_the_replay_writes_what_the_replayed_robot_sensed(episode):
    bag, replayed, _ = episode
    robot_side = ROBOT_TOPICS | set(camera_topics("palm-kinect").values()) | {PERCEIVED_HAND, PERCEIVED_OBJECT, GRASP}
    assert replayed.topics() == robot_side | {EVENTS}  # no simulator: no overview camera, no giver's hand
    replayed.check_times()
    for topic in robot_side - {TF}:
        assert len(replayed.msgs(topic)) == len(bag.msgs(topic)), topic
    first, again = bag.msgs(camera_topics("palm-kinect")["depth"]), replayed.msgs(camera_topics("palm-kinect")["depth"])
    assert all(np.array_equal(a.data, b.data) for a, b in zip(first, again))


@pytest.mark.episode
@pytest.mark.sim
def test_recording_does_not_change_the_episode(episode):
    from handoverkit.bench.episode import EpisodeSpec, run_episode
    from handoverkit.bench.policies import POLICIES
    from handoverkit.core.outcomes import read_outcomes

    _, _, out = episode
    (recorded,) = read_outcomes(out / "episodes.jsonl")
    plain = run_episode(EpisodeSpec(scene_name=SCENE, scene=SCENES.get(SCENE), seed=0, max_sim_s=SIM_S),
                        POLICIES.get("soft-open-palm").build)
    assert plain.status == recorded.status and [list(e) for e in plain.events] == [list(e) for e in recorded.events]
    assert plain.metrics["final_object_position_m"] == recorded.metrics["final_object_position_m"]
