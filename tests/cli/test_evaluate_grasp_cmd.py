"""`handoverkit evaluate grasp DIR`: a tiny synthetic tabletop folder (colour, .npy and PNG depth, masks, a
primesense-style .intr), per-frame places, totals, pictures; a frame missing a file is skipped; errors are one line."""
import argparse
import json

import imageio.v3 as iio
import numpy as np
import pytest
import torch

from handoverkit.cli.evaluate_grasp_cmd import add_parser, classify, find_frames, read_intrinsics_json
from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.model import HANetConfig, build_hanet, save_hanet

W, H = 200, 150
K = (164.0, 164.0, 99.5, 74.5)  # 2 mm a pixel at 0.65 m, an overhead RGB-D camera scaled down


def _scene(box_uv):
    """Overhead table 0.65 m away with one 4 x 4 cm box 3 cm high centred at pixel box_uv and a robot part
    (8 cm high) entering from the bottom edge; colour: green table, red box, white robot."""
    depth = np.full((H, W), 0.65, np.float32)
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[:] = (90, 200, 40)
    u0, v0 = box_uv
    half = int(0.02 * K[0] / 0.62)
    box = np.zeros((H, W), bool)
    box[v0 - half:v0 + half, u0 - half:u0 + half] = True
    depth[box] = 0.62
    rgb[box] = (200, 30, 30)
    robot = np.zeros((H, W), bool)
    robot[H - 25:, 20:90] = True
    depth[robot] = 0.57
    rgb[robot] = (240, 240, 240)
    return rgb, depth, box


def _run(argv, capsys):
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    add_parser(sub)
    args = ap.parse_args(["grasp", *argv])
    rc = args.func(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def weights(tmp_path_factory):
    d = tmp_path_factory.mktemp("w")
    torch.manual_seed(0)
    save_hanet(d / "micro.pt", build_hanet(HANetConfig(backbone="micro")))
    return str(d / "micro.pt")


@pytest.fixture()
def folder(tmp_path):
    d = tmp_path / "frames"
    d.mkdir()
    for i, uv in ((0, (100, 60)), (2, (140, 80))):
        rgb, depth, box = _scene(uv)
        iio.imwrite(d / f"color_{i}.png", rgb)
        iio.imwrite(d / f"segmask_{i}.png", (box * 255).astype(np.uint8))
        if i == 0:
            np.save(d / f"depth_{i}.npy", depth[:, :, None])
        else:
            iio.imwrite(d / f"depth_{i}.png", np.round(depth * 1000).astype(np.uint16))
    iio.imwrite(d / "color_10.png", _scene((60, 60))[0])  # no depth: reported and skipped
    (d / "primesense.intr").write_text(json.dumps({"_fx": K[0], "_fy": K[1], "_cx": K[2], "_cy": K[3],
                                                   "_width": W, "_height": H, "_frame": "cam"}))
    return d


def test_pairs_frames_by_number(folder):
    frames = find_frames(folder)
    assert [f.key for f in frames] == ["0", "2", "10"]
    assert frames[1].depth.name == "depth_2.png" and frames[1].mask.name == "segmask_2.png"
    assert frames[2].depth is None


def test_best_grasp_on_the_object_not_the_robot_with_pictures(folder, weights, tmp_path, capsys):
    out = tmp_path / "eval"
    rc, text, err = _run([str(folder), "--weights", weights, "--out", str(out)], capsys)
    assert rc == 0, err
    assert "frame 10: skipped, no depth file" in text
    assert "best on object 2/2 (100 %), border/robot 0, table 0, other 0, none 0" in text
    doc = json.loads((out / "grasp_eval.json").read_text())
    assert doc["totals"][weights]["object"] == 2 and [r["frame"] for r in doc["frames"]] == ["0", "2"]
    img = iio.imread(out / "grasp_0.png")
    assert img.shape == (H, W, 3)


def test_without_the_gate_the_places_are_still_judged(folder, weights, capsys):
    rc, text, _ = _run([str(folder), "--weights", weights, "--depth-quality", "off"], capsys)
    assert rc == 0 and "micro.pt (off): best on object" in text


def test_plain_intrinsics_keys_and_k_matrix(tmp_path):
    p = tmp_path / "k.json"
    p.write_text(json.dumps({"fx": 500, "fy": 501, "cx": 320, "cy": 240}))
    assert read_intrinsics_json(p) == ((500.0, 501.0, 320.0, 240.0), None)
    p.write_text(json.dumps({"K": [[500, 0, 320], [0, 501, 240], [0, 0, 1]], "width": 640, "height": 480}))
    assert read_intrinsics_json(p) == ((500.0, 501.0, 320.0, 240.0), (640, 480))


def test_classify_without_a_mask_never_says_object():
    from handoverkit.grasping.depth_quality import depth_quality

    rgb, depth, box = _scene((100, 60))
    q = depth_quality(depth, K, (0.0, 45.0, 90.0, -45.0))
    assert classify((100, 60), None, q) == "other" and classify((100, 60), box, q) == "object"
    assert classify((50, H - 5), box, q) == "border/robot" and classify((10, 20), box, q) == "table"
    assert classify(None, box, q) == "none"


def _one_line_error(rc, err, match):
    assert rc == 2 and err.count("\n") == 1 and err.startswith("handoverkit: error: ") and match in err, err


def test_errors_are_one_line(folder, weights, tmp_path, capsys):
    _one_line_error(*_run([str(tmp_path / "nope"), "--weights", weights], capsys)[::2], "does not exist")
    empty = tmp_path / "empty"
    empty.mkdir()
    _one_line_error(*_run([str(empty), "--weights", weights], capsys)[::2], "no frames")
    (folder / "primesense.intr").write_text("{not json")
    _one_line_error(*_run([str(folder), "--weights", weights], capsys)[::2], "not readable JSON")
    (folder / "primesense.intr").write_text(json.dumps({"f": 1}))
    _one_line_error(*_run([str(folder), "--weights", weights], capsys)[::2], "no fx, fy, cx, cy")
    (folder / "primesense.intr").unlink()
    _one_line_error(*_run([str(folder), "--weights", weights], capsys)[::2], "no intrinsics file")
    k = ",".join(map(str, K))
    _one_line_error(*_run([str(folder), "--intrinsics", k, "--weights", "nonet"], capsys)[::2], "shipped name")
    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    _one_line_error(*_run([str(folder), "--intrinsics", k, "--weights", weights, "--out", str(a_file)], capsys)[::2],
                    "is a file")


def test_a_bad_frame_is_skipped_and_no_good_frame_is_an_error(folder, weights, tmp_path, capsys):
    (folder / "depth_0.npy").write_bytes(b"garbage")
    iio.imwrite(folder / "segmask_2.png", np.zeros((10, 10), np.uint8))
    (folder / "color_10.png").unlink()
    rc, text, err = _run([str(folder), "--weights", weights], capsys)
    assert "frame 0: skipped, --depth" in text and "frame 2: skipped, mask segmask_2.png is 10x10" in text
    _one_line_error(rc, err, "no frame could be evaluated")


def test_intrinsics_for_another_size_skip_the_frame(folder, weights, capsys):
    (folder / "primesense.intr").write_text(json.dumps({"fx": 1, "fy": 1, "cx": 0, "cy": 0, "width": 640,
                                                        "height": 400}))
    rc, text, _ = _run([str(folder), "--weights", weights], capsys)
    assert rc == 2 and "the intrinsics are for 640x400" in text


def test_intrinsics_of_a_scaled_size_are_scaled_and_results_json_is_ignored(folder, weights, capsys):
    (folder / "primesense.intr").unlink()
    (folder / "camera.json").write_text(json.dumps({"fx": 2 * K[0], "fy": 2 * K[1], "cx": 2 * K[2] + 0.5,
                                                    "cy": 2 * K[3] + 0.5, "width": 2 * W, "height": 2 * H}))
    (folder / "grasp_eval.json").write_text(json.dumps({"totals": {}}))  # an earlier run's --out in the folder
    rc, text, _ = _run([str(folder), "--weights", weights], capsys)
    assert rc == 0 and "best on object 2/2" in text
    (folder / "other.json").write_text(json.dumps({"fx": 1, "fy": 1, "cx": 0, "cy": 0}))
    rc, _, err = _run([str(folder), "--weights", weights], capsys)
    _one_line_error(rc, err, "several intrinsics")


def test_jpeg_mask_is_thresholded_at_half(folder, weights, capsys):
    (folder / "segmask_0.png").unlink()
    mask = iio.imread(folder / "segmask_2.png")
    iio.imwrite(folder / "segmask_2.jpg", np.stack([mask] * 3, axis=-1), quality=60)
    (folder / "segmask_2.png").unlink()
    rc, text, _ = _run([str(folder), "--weights", weights], capsys)
    assert rc == 0 and "best on object 1/2" in text and "no mask" in text


def test_bad_intrinsics_value_is_a_config_error(tmp_path):
    p = tmp_path / "k.json"
    p.write_text(json.dumps({"fx": -1, "fy": 1, "cx": 0, "cy": 0}))
    with pytest.raises(ConfigError, match="fx, fy must be > 0"):
        read_intrinsics_json(p)
