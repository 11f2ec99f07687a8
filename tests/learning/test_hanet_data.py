"""The HANet data set generator: format, labels from the geometry, resume, multi-view nulls, options."""
import json
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet_data import FORMAT, HanetDataConfig, generate_site, load_site, parse_size
from handoverkit.learning.hanet_labels import THETAS_DEG, Obstacles, grasp_labels, obstacles_from, surface_points
from handoverkit.learning.hanet_render import Viewer, backproject, camera_pose, scaled_model
from handoverkit.learning.hanet_sites import SITES, handover_scene
from handoverkit.learning.hanet_views import MIRROR_THETAS, label_image

TINY = (32, 24)


@pytest.mark.sim
def test_a_tiny_site_writes_shards_and_the_manifest_in_the_agreed_format(tmp_path):
    cfg = HanetDataConfig(site="office", images=2, size_px=TINY, shard_size=1)
    manifest = generate_site(tmp_path, cfg, progress=False)
    assert set(manifest) == {"format", "site", "count", "size_px", "thetas_deg", "seed", "config", "seconds"}
    assert manifest["format"] == FORMAT and manifest["count"] == 2 and manifest["size_px"] == [24, 32]
    assert manifest["thetas_deg"] == [0, 45, 90, -45] and manifest["site"] == "office"
    assert sorted(p.name for p in tmp_path.glob("shard_*.npz")) == ["shard_000.npz", "shard_001.npz"]
    arrays, _ = load_site(tmp_path)
    assert arrays["rgb"].shape == (2, 24, 32, 3) and arrays["rgb"].dtype == np.uint8
    assert arrays["depth_m"].shape == (2, 24, 32) and arrays["depth_m"].dtype == np.float16
    assert arrays["labels"].shape == (2, 4, 24, 32) and arrays["labels"].dtype == np.uint8
    assert arrays["intrinsics"].shape == (2, 4) and arrays["intrinsics"].dtype == np.float32
    assert set(np.unique(arrays["labels"])) <= {0, 1, 255}
    assert arrays["rgb"].std() > 5 and (arrays["depth_m"] > 0).mean() > 0.05  # real images, real depth
    fx, fy, cx, cy = arrays["intrinsics"][0]
    assert 0 < cx < 32 and 0 < cy < 24 and abs(fx - 615 * 32 / 640) < 0.5
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["images"] == 2 and len(stats["good_pixels"]) == 4


@pytest.mark.sim
def test_resume_keeps_complete_shards_and_remakes_missing_ones_identically(tmp_path):
    cfg = HanetDataConfig(site="test-table", images=2, size_px=TINY, shard_size=1)
    generate_site(tmp_path, cfg, progress=False)
    first, second = tmp_path / "shard_000.npz", tmp_path / "shard_001.npz"
    kept_mtime, before = first.stat().st_mtime_ns, dict(np.load(second))
    second.unlink()
    manifest = generate_site(tmp_path, cfg, progress=False)
    assert first.stat().st_mtime_ns == kept_mtime and manifest["count"] == 2
    after = np.load(second)
    for key in ("rgb", "depth_m", "labels"):  # a shard comes from its own seed sequence
        np.testing.assert_array_equal(after[key], before[key])
    with pytest.raises(ConfigError, match="other options"):
        generate_site(tmp_path, replace(cfg, seed=1), progress=False)


@pytest.mark.sim
def test_multiview_reprojection_leaves_black_null_pixels_labelled_unknown(tmp_path):
    generate_site(tmp_path, HanetDataConfig(site="multiview", images=1, size_px=(64, 48)), progress=False)
    arrays, _ = load_site(tmp_path)
    null = (arrays["labels"] == 255).all(axis=1)
    assert null.any() and (~null).any()
    assert (arrays["rgb"][null] == 0).all() and (arrays["depth_m"][null] == 0).all()


@pytest.fixture(scope="module")
def marker_view():
    """A marker in a pinch, seen from the robot's side."""
    spec = replace(SITES["office"], objects=("marker",), holds=(("pinch", 1.0),), lateral_prob=0.0,
                   hand_roll_deg=(0.0, 0.0), hand_pitch_deg=(0.0, 0.0))
    scene = handover_scene(spec, np.random.default_rng(0), 160)
    viewer = Viewer(scene.model, scene.data)
    c = scene.centre_m
    direction = np.array([-1.0, 0.0, 0.3]) / np.linalg.norm([-1.0, 0.0, 0.3])
    T = camera_pose(c + 0.35 * direction, c)
    view = viewer.render(T, scaled_model("realsense-d435", 160), np.random.default_rng(0))
    yield scene, view
    viewer.close()
    scene.close()


@pytest.mark.sim
def test_labels_are_good_on_the_object_and_never_on_the_hand(marker_view):
    scene, view = marker_view
    h, w = view.geom.shape
    world, _ = backproject(view.depth_ideal_m, view.intrinsics, view.T_world_camera, np.argwhere(np.ones((h, w), bool)))
    labels = label_image(world.reshape(h, w, 3), view.depth_ideal_m > 0, view.geom, view.T_world_camera, scene, 2)
    obj = np.isin(view.geom, sorted(scene.targets[0][0]))
    hand = np.isin(view.geom, scene.giver_geoms)
    good = labels == 1
    assert good.sum() > 10 and hand.sum() > 100
    assert not good[:, ~obj].any()  # goods only on the object: none on the hand, table or background
    assert not (labels == 255).any()


def _box_world(half_m: float, hand_offset_m: float | None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    hand = "" if hand_offset_m is None else f'<geom name="hand" type="sphere" size="0.01" pos="0 {hand_offset_m} 1"/>'
    xml = f'<mujoco><worldbody><geom name="obj" type="box" size="{half_m} {half_m} {half_m}" pos="0 0 1"/>{hand}' \
          '</worldbody></mujoco>'
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def _centre_grasp(m, d, obstacles) -> np.ndarray:
    cloud = surface_points(m, d, [m.geom("obj").id])
    R = camera_pose(np.array([-0.4, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]))[:3, :3]  # looking along +x
    h = m.geom_size[m.geom("obj").id][0]
    return grasp_labels(np.array([[-h, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]), R, cloud, obstacles)[0]


@pytest.mark.sim
def test_the_label_geometry_checks_the_aperture_and_the_hand_clearance():
    none = Obstacles(centres_m=np.zeros((0, 3), np.float32), radii_m=np.zeros(0, np.float32),
                     clearance_m=np.zeros(0, np.float32))
    m, d = _box_world(0.02, None)
    # A 4 cm cube fits square on (0 and 90 deg); across its diagonal the jaws meet edges whose
    # faces lie 45 degrees off the closing axis, and it would squeeze out.
    assert _centre_grasp(m, d, none).tolist() == [True, False, True, False]
    m, d = _box_world(0.05, None)
    assert not _centre_grasp(m, d, none).any()  # a 10 cm cube fits none
    m, d = _box_world(0.02, 0.045)  # a fingertip 1.5 cm beside the cube's +y face
    obstacles = obstacles_from(m, d, [([m.geom("hand").id], 0.01)])
    good = _centre_grasp(m, d, obstacles)
    # Image x is world -y here: the jaws across image x (0 deg) and diagonally close near the
    # fingertip; across image y (90 deg: world z) they stay clear of it.
    assert not good[THETAS_DEG.index(0.0)] and good[THETAS_DEG.index(90.0)]


def test_mirroring_swaps_the_diagonals_only():
    assert [THETAS_DEG[i] for i in MIRROR_THETAS] == [0.0, -45.0, 90.0, 45.0]


@pytest.mark.parametrize("kwargs, match", [
    ({"site": "kitchen"}, "unknown site"),
    ({"site": "office", "size_px": (100, 100)}, "4:3"),
    ({"site": "office", "size_px": (1280, 960)}, "640x480"),
    ({"site": "office", "images": 0}, "images"),
])
def test_bad_options_are_one_line_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match) as exc:
        HanetDataConfig(**kwargs)
    assert "\n" not in str(exc.value)


def test_size_parsing():
    assert parse_size("160x120") == (160, 120)
    with pytest.raises(ConfigError, match="WIDTHxHEIGHT"):
        parse_size("big")
