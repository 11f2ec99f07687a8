import json

import numpy as np
import pytest

from handoverkit.learning.ahg.dataset import (
    FORMAT,
    TAXONOMIES,
    DexDataFormatError,
    load_dex_dir,
    read_dex_manifest,
    validate_dex_dir,
    validate_dex_shard,
)


def _arrays(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def test_synthetic_folder_is_valid(synth_dir):
    m = validate_dex_dir(synth_dir)
    assert m["format"] == FORMAT and m["count"] == 24 and m["frame"] == "object"
    assert m["taxonomies"] == list(TAXONOMIES)
    assert sorted(p.name for p in synth_dir.glob("shard_*.npz")) == ["shard_000.npz", "shard_001.npz", "shard_002.npz"]
    assert validate_dex_shard(synth_dir / "shard_002.npz") == 4
    data = load_dex_dir(synth_dir, limit=15)
    assert len(data) == 15 and data.points.shape == (15, 256, 3) and data.joints_rad.shape == (15, 256, 5, 20)
    assert data.graspable.dtype == np.uint8 and set(np.unique(data.graspable)) <= {0, 1}
    # every synthetic label is a real grasp: unit quaternion whose approach (tcp z) opposes the normal
    pos = data.graspable == 1
    assert pos.mean() > 0.05
    q = data.quat_wxyz[pos]
    assert np.allclose(np.linalg.norm(q, axis=1), 1, atol=1e-4)
    w, x, y, z = q.T
    approach = np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], 1)
    normals = np.broadcast_to(data.normals[:, :, None, :], pos.shape + (3,))[pos]
    assert np.allclose((approach * normals).sum(1), -1, atol=1e-3)


@pytest.mark.parametrize("edit, message", [
    (lambda a: a.pop("joints_rad"), "lacks arrays ['joints_rad']"),
    (lambda a: a.update(points=a["points"][:, :100]), "points is 10 x 100 x 3 float32, expected N x 256 x 3"),
    (lambda a: a.update(depth_m=a["depth_m"].astype(np.float64)), "depth_m is 10 x 256 x 5 float64"),
    (lambda a: a["graspable"].__setitem__((0, 0, 0), 2), "graspable holds [2], accepted 0 and 1"),
    (lambda a: a["joints_rad"].__setitem__((0, 0, 0, 0), np.nan), "joints_rad holds non-finite"),
    (lambda a: a["normals"].__setitem__((0, 0), 0.0), "normals are not unit vectors"),
    (lambda a: (a["graspable"].__setitem__((0, 0, 0), 1), a["quat_wxyz"].__setitem__((0, 0, 0), 0.3)),
     "quat_wxyz is not unit length where graspable"),
])
def test_bad_shards_give_one_line_errors(synth_dir, tmp_path, edit, message):
    arrays = _arrays(synth_dir / "shard_000.npz")
    edit(arrays)
    bad = tmp_path / "shard_000.npz"
    np.savez(bad, **arrays)
    with pytest.raises(DexDataFormatError) as exc:
        validate_dex_shard(bad, num_taxonomies=5)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_bad_manifests_and_files(synth_dir, tmp_path):
    with pytest.raises(DexDataFormatError, match="does not exist"):
        validate_dex_shard(tmp_path / "shard_009.npz")
    (tmp_path / "shard_000.npz").write_text("not a zip")
    with pytest.raises(DexDataFormatError, match="not a readable .npz"):
        validate_dex_shard(tmp_path / "shard_000.npz", num_taxonomies=5)
    with pytest.raises(DexDataFormatError, match="no manifest.json"):
        read_dex_manifest(tmp_path)
    m = json.loads((synth_dir / "manifest.json").read_text())
    for change, message in (({"format": "dex/0"}, "expected 'handoverkit-dex/1'"), ({"frame": "world"}, "accepted object, camera"),
                            ({"count": 25}, "manifest count 25 but the shards hold 24")):
        folder = tmp_path / "copy"
        folder.mkdir(exist_ok=True)
        for s in synth_dir.glob("shard_*.npz"):
            (folder / s.name).write_bytes(s.read_bytes())
        (folder / "manifest.json").write_text(json.dumps({**m, **change}))
        with pytest.raises(DexDataFormatError, match=message):
            validate_dex_dir(folder)


def test_rotated_synthetic_is_the_same_grasp_seen_in_another_frame():
    from handoverkit.learning.ahg.synthetic import make_synthetic

    plain, rot = make_synthetic(1, seed=5), make_synthetic(1, seed=5, rotate=True)
    assert plain.frame == "object" and rot.frame == "camera"
    assert np.array_equal(plain.graspable, rot.graspable) and np.array_equal(plain.depth_m, rot.depth_m)
    d = lambda p: np.linalg.norm(p[0][:, None] - p[0][None], axis=-1)  # noqa: E731
    assert np.allclose(d(plain.points), d(rot.points), atol=1e-5)
    # one rotation R maps normals and hand frames alike: n_rot . approach_rot == n . approach
    pos = rot.graspable[0] == 1
    q = rot.quat_wxyz[0][pos]
    w, x, y, z = q.T
    approach = np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], 1)
    normals = np.broadcast_to(rot.normals[0][:, None, :], pos.shape + (3,))[pos]
    assert pos.any() and np.allclose((approach * normals).sum(1), -1, atol=1e-3)
