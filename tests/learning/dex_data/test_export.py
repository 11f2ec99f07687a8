import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import matrix_to_quat, quat_to_matrix
from handoverkit.learning.ahg.dataset import load_dex_dir, validate_dex_dir
from handoverkit.learning.dex_data.annotate import AnnotationConfig
from handoverkit.learning.dex_data.export import camera_optical_pose, export_ahg, parse_range, view_sample
from handoverkit.learning.dex_data.generate import DexDataConfig, generate
from handoverkit.sim.effectors.dexterous import TCP_POS, TCP_QUAT


@pytest.mark.sim
def test_one_small_object_exports_to_a_valid_ahg_folder(tmp_path):
    cfg = DexDataConfig(objects=1, views=1, split="novel", annotation=AnnotationConfig(
        points=2, depths_m=(0.02,), rotations=1, taxonomies=("precision-sphere", "large-wrap")))
    generate(tmp_path / "gen", cfg, progress=False)
    (tmp_path / "gen" / "object-00001.123.tmp.npz").write_bytes(b"cut")  # a killed generator's leftover
    m = export_ahg(tmp_path / "gen", tmp_path / "ahg")
    assert m == validate_dex_dir(tmp_path / "ahg")
    assert m["count"] == 4 and m["frame"] == "camera" and m["taxonomies"] == ["precision_sphere", "large_wrap"]
    d = load_dex_dir(tmp_path / "ahg")
    assert d.points.shape == (4, 256, 3) and d.graspable.shape == (4, 256, 2)
    # optical frame: the object lies ~45 cm in front of each camera, normals face the camera
    assert np.all((d.points[..., 2] > 0.3) & (d.points[..., 2] < 0.6))
    assert ((d.normals * -d.points).sum(-1) > 0).mean() > 0.99


def _fake_shard(base_pos, base_quat):
    rng = np.random.default_rng(0)
    eye, R_wc = camera_optical_pose(0)
    # a flat 10 x 10 cm patch through the origin, facing camera 0
    u, v = R_wc[:, 0], R_wc[:, 1]
    pts = np.array([a * u + b * v for a, b in rng.uniform(-0.05, 0.05, (300, 2))])
    P = 1024
    z = {"view_count": np.array([300]), "view_points_m": np.full((1, P, 3), np.nan),
         "view_graspable": np.zeros((1, P, 5), bool), "view_hand_pos_m": np.full((1, P, 5, 3), np.nan),
         "view_hand_quat_wxyz": np.full((1, P, 5, 4), np.nan), "view_joints_rad": np.full((1, P, 5, 20), np.nan)}
    z["view_points_m"][0, :300] = pts
    z["view_graspable"][0, :300, 4] = True
    z["view_hand_pos_m"][0, :300, 4] = base_pos
    z["view_hand_quat_wxyz"][0, :300, 4] = base_quat
    z["view_joints_rad"][0, :300, 4] = 0.5
    return z, pts, eye, R_wc


def test_a_registered_grasp_becomes_the_tcp_pose_in_the_camera_frame():
    R_wb = quat_to_matrix(np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2]))
    base_pos = np.array([0.01, -0.02, 0.03])
    z, pts, eye, R_wc = _fake_shard(base_pos, matrix_to_quat(R_wb))
    s = view_sample(z, 0, [0, 4], np.random.default_rng(1))
    assert s is not None and s["graspable"].shape == (256, 2)
    assert s["graspable"][:, 1].all() and not s["graspable"][:, 0].any()
    R_tcp_w = R_wb @ quat_to_matrix(np.array(TCP_QUAT))
    assert np.allclose(quat_to_matrix(s["quat_wxyz"][0, 1].astype(float)), R_wc.T @ R_tcp_w, atol=1e-5)
    # the patch's normal is the camera's -z; the depth is the tcp's offset along it: the same for all points
    assert np.allclose(s["normals"], [0, 0, -1], atol=1e-3)
    tcp_w = base_pos + R_wb @ np.array(TCP_POS)
    assert np.allclose(s["depth_m"][:, 1], (0 - tcp_w) @ (-R_wc[:, 2]), atol=1e-4)
    assert np.allclose(s["joints_rad"][:, 1], 0.5) and np.all(s["joints_rad"][:, 0] == 0)
    assert np.allclose(s["quat_wxyz"][:, 0], [1, 0, 0, 0])  # not graspable: the format's filler
    assert np.allclose(s["points"] @ R_wc.T + eye, pts[np.abs(pts[:, None] - (s["points"] @ R_wc.T + eye)[None]).sum(-1).argmin(0)], atol=1e-6)


def test_bad_input_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="no object-NNNNN.npz"):
        export_ahg(tmp_path, tmp_path / "out")
    with pytest.raises(ConfigError, match="START:STOP"):
        parse_range("a:b")
    assert parse_range("2:5") == [2, 3, 4] and parse_range("1,7") == [1, 7]
