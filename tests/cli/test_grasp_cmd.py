"""`handoverkit grasp predict`: JSON and overlay from PNG/.npy depth at odd sizes; bad input is one line, exit 2."""
import argparse
import json

import imageio.v3 as iio
import numpy as np
import pytest
import torch

from handoverkit.cli.grasp_cmd import add_grasp_parser
from handoverkit.core.errors import HandoverkitError
from handoverkit.learning.hanet.model import HANetConfig, build_hanet, save_hanet

H, W = 45, 61
K = "70,70,30.5,22"


def _run(argv):
    """What cli/main.py does with a subcommand: its function, HandoverkitError -> one line, exit 2."""
    ap = argparse.ArgumentParser()
    add_grasp_parser(ap.add_subparsers(dest="cmd", required=True))
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except HandoverkitError as exc:
        print(f"error: {exc}")
        return 2


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("grasp")
    torch.manual_seed(0)
    save_hanet(d / "micro.pt", build_hanet(HANetConfig(backbone="micro")))
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
    iio.imwrite(d / "rgb.png", rgb)
    iio.imwrite(d / "gray.png", rgb[:, :, 0])
    iio.imwrite(d / "rgba.png", np.concatenate([rgb, np.full((H, W, 1), 255, np.uint8)], axis=2))
    depth_mm = rng.integers(300, 600, (H, W)).astype(np.uint16)
    depth_mm[::4] = 0  # missing rows
    iio.imwrite(d / "depth.png", depth_mm)
    depth_m = depth_mm.astype(np.float32) / 1000.0
    depth_m[1::5] = np.nan
    np.save(d / "depth.npy", depth_m)
    np.save(d / "depth1.npy", depth_m[:, :, None])
    np.save(d / "half.npy", depth_m[::2, ::2][:23, :31])  # 31x23: a scale factor of about 2 off the RGB
    np.save(d / "other.npy", np.full((H, W // 2), 0.4, np.float32))
    np.save(d / "ints.npy", depth_mm)
    np.save(d / "three.npy", np.zeros((H, W, 3), np.float32))
    return d


@pytest.mark.parametrize("rgb, depth", [("rgb.png", "depth.png"), ("gray.png", "depth.npy"),
                                        ("rgba.png", "depth1.npy"), ("rgb.png", "half.npy")])
def test_predict_writes_json_and_overlay(files, tmp_path, rgb, depth):
    out, ov = tmp_path / "g.json", tmp_path / "g.png"
    rc = _run(["grasp", "predict", str(files / "micro.pt"), "--rgb", str(files / rgb), "--depth", str(files / depth),
               "--intrinsics", K, "--top-k", "4", "--out", str(out), "--overlay", str(ov)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["image_size"] == [W, H] and doc["model"].endswith("micro.pt")
    assert 1 <= len(doc["candidates"]) <= 4
    scores = [c["score"] for c in doc["candidates"]]
    assert scores == sorted(scores, reverse=True)
    for c in doc["candidates"]:
        u, v = c["pixel"]
        assert 0 <= u < W and 0 <= v < H
        assert c["theta_deg"] in (0.0, 45.0, 90.0, -45.0) and c["psi_deg"] is None
        assert 0.29 < c["position_m"][2] < 0.61
        assert abs(np.linalg.norm(c["quat_wxyz"]) - 1.0) < 1e-6
    img = iio.imread(ov)
    assert img.shape == (2 * H, 2 * W, 3)
    assert not list(tmp_path.glob(".*tmp*"))  # atomic writes leave no temporaries


def test_depth_scale_and_stdout(files, capsys):
    rc = _run(["grasp", "predict", str(files / "micro.pt"), "--rgb", str(files / "rgb.png"),
               "--depth", str(files / "depth.png"), "--intrinsics", K, "--depth-scale", "0.002", "--top-k", "1"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert 0.59 < doc["candidates"][0]["position_m"][2] < 1.21  # millimetre values read as 2 mm units


@pytest.mark.parametrize("change, msg", [
    ({"--rgb": "missing.png"}, "does not exist"),
    ({"--depth": "missing.npy"}, "does not exist"),
    ({"--depth": "other.npy"}, "must match or differ by one scale factor"),
    ({"--depth": "ints.npy"}, "must be float metres"),
    ({"--depth": "three.npy"}, "expected H x W or H x W x 1"),
    ({"--depth": "micro.pt.json"}, "not a readable image"),
    ({"--intrinsics": "1,2,3"}, "expected fx,fy,cx,cy"),
    ({"--intrinsics": "0,70,30,20"}, "fx and fy > 0"),
    ({"--depth-scale": "-1"}, "--depth-scale"),
    ({"--top-k": "0"}, "--top-k"),
    ({"model": "nope.pt"}, "neither a shipped name"),
])
def test_bad_input_is_one_line_exit_2(files, capsys, change, msg):
    opts = {"model": str(files / "micro.pt"), "--rgb": str(files / "rgb.png"), "--depth": str(files / "depth.npy"),
            "--intrinsics": K}
    for k, v in change.items():
        opts[k] = v if k in ("--intrinsics", "--depth-scale", "--top-k", "model") else str(files / v)
    argv = ["grasp", "predict", opts.pop("model")] + [x for kv in opts.items() for x in kv]
    assert _run(argv) == 2
    out = capsys.readouterr().out.strip()
    assert out.startswith("error: ") and msg in out and "\n" not in out


def _tabletop(d):
    """An overhead table 0.65 m away, a 4 x 4 cm box 3 cm high in the middle, a robot part 8 cm high entering
    from the bottom edge (what the net liked on real frames)."""
    h, w = 120, 160
    depth = np.full((h, w), 0.65, np.float32)
    depth[56:65, 76:85] = 0.62
    depth[h - 20:, 10:70] = 0.57
    rgb = np.full((h, w, 3), 120, np.uint8)
    iio.imwrite(d / "t_rgb.png", rgb)
    np.save(d / "t_depth.npy", depth)
    return "131,131,79.5,59.5"  # 5 mm a pixel at 0.65 m


@pytest.mark.parametrize("mode, used", [("tabletop", True), ("auto", True), ("off", False)])
def test_depth_quality_keeps_the_best_grasp_on_the_object(files, tmp_path, mode, used):
    k = _tabletop(tmp_path)
    out = tmp_path / "g.json"
    rc = _run(["grasp", "predict", str(files / "micro.pt"), "--rgb", str(tmp_path / "t_rgb.png"),
               "--depth", str(tmp_path / "t_depth.npy"), "--intrinsics", k, "--depth-quality", mode, "--out", str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["depth_quality"]["used"] is used and doc["depth_quality"]["mode"] == mode
    if used:
        verdicts = sorted(c["reason"] for c in doc["depth_quality"]["components"])
        assert verdicts == ["", "border"]
        assert doc["candidates"], doc
        for c in doc["candidates"]:
            u, v = c["pixel"]
            assert 76 <= u < 85 and 56 <= v < 65
            assert c["source"] in ("hanet", "geometry")


def test_auto_leaves_a_view_without_a_table_to_the_maps(files, tmp_path):
    out = tmp_path / "g.json"
    assert _run(["grasp", "predict", str(files / "micro.pt"), "--rgb", str(files / "rgb.png"), "--depth",
                 str(files / "depth.npy"), "--intrinsics", K, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["depth_quality"] == {"mode": "auto", "used": False}
