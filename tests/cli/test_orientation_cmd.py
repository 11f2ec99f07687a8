"""`orientation learn` and `orientation generate`: the learned file, and for bad input one stderr
line naming the file with exit code 2, never a traceback."""
import argparse
import json

import numpy as np
import pytest

from handoverkit.cli.orientation_cmd import add_orientation_parser
from handoverkit.grasping.orientation import ObservationOrientation
from handoverkit.grasping.orientation_data import generate_observations


def _run(*argv: str) -> int:
    p = argparse.ArgumentParser(prog="handoverkit")
    sub = p.add_subparsers(dest="command", required=True)
    add_orientation_parser(sub)
    args = p.parse_args(list(argv))
    return args.func(args)


def _one_error_line(capsys, *must_contain: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("handoverkit: error: ") and "Traceback" not in err, err
    for text in must_contain:
        assert text in err, (text, err)
    return err


def test_generate_then_learn_writes_the_documented_file(tmp_path, capsys):
    obs = tmp_path / "obs"
    assert _run("orientation", "generate", str(obs), "--per-class", "3", "--seed", "2") == 0
    assert sorted(p.name for p in (obs / "mug").iterdir()) == ["obs_000.npy", "obs_001.npy", "obs_002.npy"]
    for name in [p.name for p in obs.iterdir() if p.name not in ("mug", "spoon")]:  # keep learning fast
        for f in (obs / name).iterdir():
            f.unlink()
        (obs / name).rmdir()
    (obs / "spoon" / "obs_000.npy").rename(obs / "spoon" / "a.npy.1")  # any file name is an observation
    out = tmp_path / "o.json"
    assert _run("orientation", "learn", str(obs), "--out", str(out), "--restarts", "5") == 0
    assert "wrote" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["format"] == "handoverkit-orientations/1" and set(doc["classes"]) == {"mug", "spoon"}
    assert doc["classes"]["spoon"]["n_observations"] == 3 and doc["classes"]["mug"]["affordances"] == [1, 4]
    assert ObservationOrientation.from_file(out).nearest_class({1, 3}) == "spoon"


@pytest.fixture
def obs(tmp_path):
    generate_observations(tmp_path / "obs", per_class=2, classes=["cup", "knife"])
    return tmp_path / "obs"


def test_a_file_that_is_not_npy_names_the_file(obs, tmp_path, capsys):
    (obs / "knife" / "notes.txt").write_text("hello")
    assert _run("orientation", "learn", str(obs), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "notes.txt", "not a readable NumPy .npy file")
    assert not (tmp_path / "o.json").exists()


def test_a_scaled_and_sheared_transform_is_learned_and_reported(obs, tmp_path, capsys):
    T = np.eye(4)
    T[:3, :3] = 1.5 * np.array([[1, 0.1, 0], [0, 1, 0], [0, 0, 1.2]])
    with (obs / "cup" / "transformation.npy7").open("wb") as fh:  # the seed's authors' file names
        np.save(fh, T)
    out = tmp_path / "o.json"
    assert _run("orientation", "learn", str(obs), "--out", str(out), "--restarts", "3") == 0
    printed = capsys.readouterr().out
    s = np.linalg.svd(T[:3, :3], compute_uv=False)
    line = next(x for x in printed.splitlines() if x.startswith("cup/transformation.npy7"))
    assert f"singular values {s[0]:.4f} {s[1]:.4f} {s[2]:.4f}" in line and f"max |s-1| {s[0] - 1:.4f}" in line
    assert "median quat wxyz" in printed
    doc = json.loads(out.read_text())
    assert doc["method"] == "median" and doc["classes"]["cup"]["max_off_rotation"] == pytest.approx(s[0] - 1, abs=1e-6)
    assert doc["observations"]["cup/transformation.npy7"]["singular_values"] == pytest.approx(s, abs=1e-6)
    assert doc["observations"]["knife/obs_000.npy"]["off_rotation"] < 1e-9
    assert _run("orientation", "learn", str(obs), "--out", str(out), "--method", "mean") == 0
    assert json.loads(out.read_text())["method"] == "mean" and "mean quat wxyz" in capsys.readouterr().out


def test_a_degenerate_transform_names_the_file(obs, tmp_path, capsys):
    T = np.eye(4)
    T[:3, :3] = [[1, 0.3, 0], [0, 1, 0], [0, 0, 0]]
    np.save(obs / "cup" / "flat.npy", T)
    assert _run("orientation", "learn", str(obs), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "flat.npy", "rank-deficient", "accepted: a rotation, possibly with scale")
    (obs / "cup" / "flat.npy").unlink()
    np.save(obs / "cup" / "mirror.npy", np.diag([1.0, -1.0, 1.0, 1.0]))
    assert _run("orientation", "learn", str(obs), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "mirror.npy", "reflection")
    assert not (tmp_path / "o.json").exists()


def test_an_unknown_method_is_one_line(obs, tmp_path, capsys):
    assert _run("orientation", "learn", str(obs), "--out", str(tmp_path / "o.json"), "--method", "avg") == 2
    _one_error_line(capsys, "unknown orientation method 'avg'", "accepted: median, mean")


def test_a_wrong_shape_names_the_file(obs, tmp_path, capsys):
    np.save(obs / "cup" / "flat.npy", np.zeros(16))
    assert _run("orientation", "learn", str(obs), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "flat.npy", "(16,) array", "4 x 4")


def test_an_empty_class_folder_names_the_folder(obs, tmp_path, capsys):
    (obs / "mug").mkdir()
    assert _run("orientation", "learn", str(obs), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "mug", "empty class folder")


def test_an_empty_obs_dir_and_an_unknown_class(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert _run("orientation", "learn", str(tmp_path / "empty"), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "empty", "no class folders")
    (tmp_path / "odd" / "teapot").mkdir(parents=True)
    assert _run("orientation", "learn", str(tmp_path / "odd"), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "teapot", "unknown class", "accepted: bottle")
    assert _run("orientation", "learn", str(tmp_path / "none"), "--out", str(tmp_path / "o.json")) == 2
    _one_error_line(capsys, "none", "no such folder")


def test_generate_rejects_a_bad_count(tmp_path, capsys):
    assert _run("orientation", "generate", str(tmp_path / "g"), "--per-class", "0") == 2
    _one_error_line(capsys, "per_class must be >= 1")
