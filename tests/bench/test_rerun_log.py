"""`--rerun FILE.rrd` writes a rerun recording; read back, it holds what docs/viewer.md promises."""
import sys
from pathlib import Path

import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
from handoverkit.bench.rerun_log import GRASP_ARROW_M, HAND_AXIS_M, RerunLogger, rerun_paths
from handoverkit.cli.main import main
from handoverkit.core.errors import HandoverkitError
from handoverkit.sim.scenes import SCENES

SCENE = "open-palm-golf-ball"


@pytest.fixture(scope="module")
def dataframe():
    """rerun.dataframe, in rerun's strict mode: a value rerun cannot convert (numpy 1 lacks
    `asarray(copy=)`) raises instead of being dropped with a warning, so every value must come through."""
    rr = pytest.importorskip("rerun")
    import rerun.dataframe
    from rerun.error_utils import strict_mode

    was = strict_mode()
    rr.set_strict_mode(True)
    yield rerun.dataframe
    rr.set_strict_mode(was)


class Recording:
    def __init__(self, dataframe, path: Path) -> None:
        self.rec = dataframe.load_recording(str(path))
        self.columns = {(c.entity_path, c.component_name.split(".")[-1]) for c in self.rec.schema().component_columns()}

    def entities(self) -> set[str]:
        return {e for e, _ in self.columns}

    def rows(self, entity: str, component: str) -> list:
        """The non-empty values logged on the sim_time timeline, in time order (each a batch: a list)."""
        assert (entity, component) in self.columns, f"{entity}:{component} missing; have {sorted(self.entities())}"
        table = self.rec.view(index="sim_time", contents={entity: [component]}).select().read_all()
        name = next(n for n in table.schema.names if n.startswith(f"{entity}:"))
        return [v for v in table.column(name).to_pylist() if v]

    def times_s(self) -> np.ndarray:
        table = self.rec.view(index="sim_time", contents="/**").select().read_all()
        return np.array([t.total_seconds() for t in table.column("sim_time").to_pylist()])


@pytest.fixture(scope="module")
def episode_rrd(tmp_path_factory, dataframe):
    out = tmp_path_factory.mktemp("rerun_episode")
    path = out / "episode.rrd"
    assert main(["episode", SCENE, "--policy", "soft-open-palm", "--episodes", "1", "--max-sim-s", "1.5",
                 "--out", str(out), "--rerun", str(path)]) == 0
    return Recording(dataframe, path)


def _perception_camera(rec: Recording) -> str:
    cams = [e for e in rec.entities() if e.startswith("/world/cameras/") and e.endswith("/image/depth")]
    assert len(cams) == 1, cams
    return cams[0].removesuffix("/image/depth")


@pytest.mark.episode
@pytest.mark.sim
def test_an_episode_recording_has_the_overview_camera_tool_path_and_forces(episode_rrd):
    rec = episode_rrd
    t = rec.times_s()
    assert 1.4 < t.max() < 1.7 and t.min() >= 0
    images = rec.rows("/world/cameras/overview/image", "Blob")
    assert 6 <= len(images) <= 10  # every 0.2 s of 1.5 s
    assert rec.rows("/world/cameras/overview/image", "PinholeProjection")
    assert rec.rows("/world/cameras/overview", "Translation3D")
    poses = rec.rows("/world/robot/tool", "Translation3D")
    assert 60 <= len(poses) <= 90  # every 20 ms, not every 2 ms period
    path = rec.rows("/world/robot/tool_path", "LineStrip3D")
    strip = np.array(path[-1][0])
    assert strip.shape[1] == 3 and len(strip) >= 2 and len(path) <= len(poses)
    assert np.allclose(strip[-1], poses[-1][0], atol=0.01)  # the path ends at the tool
    for key in ("human_contact_n", "grip_n", "wrist_n"):
        values = np.array([v[0] for v in rec.rows(f"/forces/{key}", "Scalar")])
        assert len(values) == len(poses) and np.all(np.isfinite(values)) and np.all(values >= 0), key
    wrist = np.array([v[0] for v in rec.rows("/forces/wrist_n", "Scalar")])
    assert wrist.max() > 1.0  # the effector's weight at least
    events = [v[0] for v in rec.rows("/events", "Text")]
    assert "phase perceive" in events and "timeout" in events[-1]


@pytest.mark.episode
@pytest.mark.sim
def test_an_episode_recording_has_the_pipelines_perception_in_the_world(episode_rrd):
    rec = episode_rrd
    cam = _perception_camera(rec)
    depth = rec.rows(f"{cam}/image/depth", "ImageBuffer")
    assert len(depth) >= 1 and len(rec.rows(f"{cam}/image", "Blob")) == len(depth)
    cloud = rec.rows(f"/world/points/{cam.rsplit('/', 1)[-1]}", "Position3D")
    assert len(cloud) == len(depth) and len(cloud[-1]) > 1000
    kps = np.array(rec.rows(f"{cam}/image/keypoints", "Position2D")[-1])
    assert kps.shape == (21, 2)
    box_centers = rec.rows("/world/perception/object/box", "PoseTranslation3D")
    half = np.array(rec.rows("/world/perception/object/box", "HalfSize3D")[-1][0])
    assert np.all((half > 0.002) & (half < 0.1)), half  # a golf ball, ~4.3 cm across
    offered = np.array(SCENES.get(SCENE).giver.object_position_m)
    assert np.linalg.norm(np.array(box_centers[-1][0]) - offered) < 0.12  # in the world, where the ball is offered
    points = np.array(rec.rows("/world/perception/object/points", "Position3D")[-1])
    assert len(points) > 20 and np.linalg.norm(points.mean(axis=0) - box_centers[-1][0]) < 0.05
    axes = np.array(rec.rows("/world/perception/hand", "Vector3D")[-1])
    assert np.allclose(np.linalg.norm(axes, axis=1), HAND_AXIS_M, atol=1e-4)
    assert rec.rows("/world/perception/hand/plane", "HalfSize3D")
    assert rec.rows("/world/perception/hand/keypoints", "Position3D")
    plan = np.array(rec.rows("/world/grasps/plan", "Vector3D")[-1])  # planned within 1.5 s: the reach began
    assert np.allclose(np.linalg.norm(plan, axis=1), GRASP_ARROW_M, atol=1e-4)
    assert len(rec.rows("/world/grasps/plan", "score")) == 1


@pytest.mark.sim
def test_perceive_writes_the_frame_and_what_was_found(tmp_path, dataframe, capsys):
    path = tmp_path / "perceive.rrd"
    assert main(["perceive", "--scene", SCENE, "--out", str(tmp_path), "--rerun", str(path)]) == 0
    assert "rerun recording" in capsys.readouterr().out
    rec = Recording(dataframe, path)
    cam = "/world/cameras/front"
    assert len(rec.rows(f"{cam}/image", "Blob")) == 1 and rec.rows(f"{cam}/image", "PinholeProjection")
    assert len(rec.rows(f"{cam}/image/depth", "ImageBuffer")) == 1
    assert len(rec.rows("/world/points/front", "Position3D")[0]) > 1000
    assert len(rec.rows(f"{cam}/image/keypoints", "Position2D")[0]) == 21
    assert len(rec.rows("/world/perception/object/points", "Position3D")[0]) > 20
    assert len(rec.rows("/world/perception/object/box", "HalfSize3D")[0]) == 1
    assert rec.rows("/perception/status", "Text")[0][0].startswith("box found")


def test_grasps_are_logged_with_their_scores(tmp_path, dataframe):
    from handoverkit.core.geometry import Pose

    path = tmp_path / "grasps.rrd"
    with RerunLogger(path) as log:
        log.log_grasps([Pose(position_m=(0.1 * k, 0.0, 1.0)) for k in range(5)], [0.5, 0.4, 0.3, 0.2, 0.1], t_s=0.5)
    rec = Recording(dataframe, path)
    assert rec.rows("/world/grasps", "score") == [[0.5, 0.4, 0.3, 0.2, 0.1]]
    tips = np.array(rec.rows("/world/grasps", "Position3D")[0]) + np.array(rec.rows("/world/grasps", "Vector3D")[0])
    assert np.allclose(tips, [[0.1 * k, 0.0, 1.0] for k in range(5)], atol=1e-6)  # the arrows end at the grasps


def test_several_episodes_get_one_file_each():
    jobs = [EpisodeJob(spec=EpisodeSpec(scene_name=SCENE, scene=SCENES.get(SCENE), seed=s), policy="soft-open-palm")
            for s in (3, 4)]
    assert rerun_paths("runs/ep.rrd", jobs[:1]) == [Path("runs/ep.rrd")]
    assert rerun_paths("runs/ep.rrd", jobs) == [Path("runs/ep_open-palm-golf-ball_golf-ball_3.rrd"),
                                                Path("runs/ep_open-palm-golf-ball_golf-ball_4.rrd")]


def test_rerun_in_parallel_processes_is_refused(capsys):
    assert main(["episode", SCENE, "--policy", "soft-open-palm", "--episodes", "2", "--jobs", "2",
                 "--out", "/tmp/hk-rerun-jobs", "--rerun", "/tmp/hk-rerun-jobs/x.rrd"]) == 2
    assert "leave --jobs at 1" in capsys.readouterr().err


def test_without_rerun_sdk_the_error_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun raises ImportError
    with pytest.raises(HandoverkitError, match=r"pip install 'handoverkit\[viewer\]'"):
        RerunLogger(tmp_path / "x.rrd")
