"""`affordance segment`: label .npy and overlay from images of any kind; one-line errors, exit 2."""
import argparse

import numpy as np
import pytest

from handoverkit.cli.affordance_cmd import add_affordance_parser, draw_affordance_overlay, read_rgb

cv2 = pytest.importorskip("cv2")
pytest.importorskip("torch")


def _run(*argv: str) -> int:
    p = argparse.ArgumentParser(prog="handoverkit")
    sub = p.add_subparsers(dest="command", required=True)
    add_affordance_parser(sub)
    args = p.parse_args(["affordance", "segment", *argv])
    return args.func(args)


@pytest.fixture(scope="module")
def weights(small_affordance_weights):
    return small_affordance_weights


@pytest.fixture
def image(tmp_path):
    rgb = np.random.default_rng(0).integers(0, 255, (45, 61, 3), np.uint8)
    path = tmp_path / "img.png"
    cv2.imwrite(str(path), rgb[..., ::-1])
    return rgb, path


def test_writes_labels_and_overlay(tmp_path, image, weights, capsys):
    rgb, path = image
    out, overlay = tmp_path / "labels.npy", tmp_path / "overlay.png"
    assert _run(str(path), "--out", str(out), "--overlay", str(overlay), "--weights", weights) == 0
    labels = np.load(out)
    assert labels.shape == (45, 61) and labels.dtype == np.uint8 and labels.max() <= 7
    png = cv2.imread(str(overlay))
    assert png.shape[0] > 45 and png.shape[1] >= 61  # the image with a legend below
    assert "61 x 45" in capsys.readouterr().out
    assert _run(str(path), "--out", str(out), "--weights", weights) == 0  # replacing says so
    assert "(replaced)" in capsys.readouterr().out
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]


def test_grayscale_rgba_and_both_depth_kinds(tmp_path, image, weights):
    rgb, path = image
    gray, rgba = tmp_path / "g.png", tmp_path / "a.png"
    cv2.imwrite(str(gray), rgb[..., 0])
    cv2.imwrite(str(rgba), np.concatenate([rgb[..., ::-1], np.full((45, 61, 1), 255, np.uint8)], 2))
    assert read_rgb(gray).shape == (45, 61, 3) and np.array_equal(read_rgb(rgba), rgb)
    d16, dnpy = tmp_path / "d.png", tmp_path / "d.npy"
    cv2.imwrite(str(d16), np.full((45, 61), 800, np.uint16))
    np.save(dnpy, np.full((45, 61, 1), np.nan, np.float32))
    for src, depth in ((gray, d16), (rgba, dnpy)):
        assert _run(str(src), "--depth", str(depth), "--out", str(tmp_path / "o.npy"), "--weights", weights) == 0


def test_bad_input_is_one_line_exit_2(tmp_path, image, weights, capsys):
    rgb, path = image
    out = str(tmp_path / "o.npy")
    small = tmp_path / "small.npy"
    np.save(small, np.ones((10, 10), np.float32))
    ints = tmp_path / "ints.npy"
    np.save(ints, np.ones((45, 61), np.int32))
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not an image")
    d8 = tmp_path / "d8.png"
    cv2.imwrite(str(d8), rgb[..., 0])
    cases = [((str(path), "--depth", str(small), "--out", out), "must match"),
             ((str(path), "--depth", str(ints), "--out", out), "float"),
             ((str(path), "--depth", str(d8), "--out", out), "16-bit"),
             ((str(junk), "--out", out), "not a readable image"),
             ((str(tmp_path / "none.png"), "--out", out), "no image file"),
             ((str(path), "--out", str(tmp_path / "o.txt")), ".npy"),
             ((str(path), "--out", str(tmp_path / "missing" / "o.npy")), "does not exist"),
             ((str(path), "--out", out, "--weights", str(tmp_path / "none.pt")), "train_affordance.py")]
    for argv, message in cases:
        extra = () if "--weights" in argv else ("--weights", weights)
        assert _run(*argv, *extra) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err and err.count("\n") == 1, (argv, err)
    assert not (tmp_path / "o.npy").exists()


def test_overlay_tints_labelled_pixels_only():
    rgb = np.full((20, 30, 3), 100, np.uint8)
    labels = np.zeros((20, 30), np.uint8)
    labels[5:10, 5:10] = 1
    img = draw_affordance_overlay(rgb, labels)
    assert np.array_equal(img[0, 0], rgb[0, 0]) and not np.array_equal(img[7, 7], rgb[7, 7])
