"""The handoverkit-hanet/1 format: the toy generator writes it, bad folders fail in one line."""
import json

import numpy as np
import pytest

from handoverkit.learning.hanet.dataset import DataFormatError, load_site, write_site
from handoverkit.learning.hanet.toy import make_toy_site, make_toy_sites


def test_toy_sites_follow_the_format(tmp_path):
    made = make_toy_sites(tmp_path, count=4, test_count=3)
    assert [p.name for p in made["train"]] == ["A", "B", "C"]
    site = load_site(made["train"][1])
    manifest = json.loads((made["train"][1] / "manifest.json").read_text())
    assert manifest == {"format": "handoverkit-hanet/1", "site": "B", "count": 4, "size_px": [24, 32],
                        "thetas_deg": [0, 45, 90, -45]}
    assert site.rgb.shape == (4, 24, 32, 3) and site.rgb.dtype == np.uint8
    assert site.depth_m.dtype == np.float16 and site.labels.shape == (4, 4, 24, 32)
    assert set(np.unique(site.labels)) <= {0, 1, 255} and (site.labels == 1).any(axis=(1, 2, 3)).all()
    # sites differ in background colour (non-IID): the corner pixels' mean colours differ
    a, b = load_site(made["train"][0]).rgb[:, 0, 0].mean(0), site.rgb[:, 0, 0].mean(0)
    assert np.abs(a - b).max() > 20


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_bad_folders_give_one_line_errors(tmp_path):
    with pytest.raises(DataFormatError) as e:
        load_site(tmp_path / "nope")
    assert "does not exist" in _one_line(e)
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataFormatError) as e:
        load_site(tmp_path / "empty")
    assert "no manifest.json" in _one_line(e)
    good = make_toy_site(tmp_path / "g", site="g", count=2)
    manifest = json.loads((good / "manifest.json").read_text())
    (good / "manifest.json").write_text(json.dumps({**manifest, "format": "other/2"}))
    with pytest.raises(DataFormatError) as e:
        load_site(good)
    assert "expected 'handoverkit-hanet/1'" in _one_line(e)
    (good / "manifest.json").write_text(json.dumps({**manifest, "count": 5}))
    with pytest.raises(DataFormatError) as e:
        load_site(good)
    assert "count 5" in _one_line(e)
    (good / "manifest.json").write_text("{not json")
    with pytest.raises(DataFormatError) as e:
        load_site(good)
    assert "not valid JSON" in _one_line(e)


def test_bad_arrays_are_named_with_the_expected_shape(tmp_path):
    good = make_toy_site(tmp_path / "g", site="g", count=2)
    with np.load(good / "shard_000.npz") as z:
        arrays = dict(z)
    np.savez(good / "shard_000.npz", **{**arrays, "depth_m": arrays["depth_m"].astype(np.float32)})
    with pytest.raises(DataFormatError, match="depth_m is 2 x 24 x 32 float32, expected 2 x 24 x 32 float16"):
        load_site(good)
    labels = arrays["labels"].copy()
    labels[0, 0, 0, 0] = 7
    np.savez(good / "shard_000.npz", **{**arrays, "labels": labels})
    with pytest.raises(DataFormatError, match=r"labels hold \[7\]"):
        load_site(good)
    np.savez(good / "shard_000.npz", rgb=arrays["rgb"])
    with pytest.raises(DataFormatError, match="lacks arrays"):
        load_site(good)
    (good / "shard_000.npz").write_text("garbage")
    with pytest.raises(DataFormatError, match="not a readable .npz"):
        load_site(good)


def test_write_site_shards_and_reloads(tmp_path):
    rgb = np.zeros((5, 6, 8, 3), np.uint8)
    depth = np.ones((5, 6, 8), np.float16)
    labels = np.zeros((5, 4, 6, 8), np.uint8)
    folder = write_site(tmp_path / "s", site="s", rgb=rgb, depth_m=depth, labels=labels, shard_size=2)
    assert sorted(p.name for p in folder.glob("shard_*.npz")) == ["shard_000.npz", "shard_001.npz", "shard_002.npz"]
    assert len(load_site(folder)) == 5
