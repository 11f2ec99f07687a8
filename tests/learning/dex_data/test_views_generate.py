import argparse
import json

import numpy as np
import pytest

from handoverkit.learning.dex_data.annotate import AnnotationConfig
from handoverkit.learning.dex_data.generate import DexDataConfig, generate, shard_path
from handoverkit.learning.dex_data.views import RADIUS_M, register, render_partial_clouds


def _ann():
    # two surface points; the first has a successful pen pinch (taxonomy 1), the second only a failure
    return {"points_m": np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]), "point_index": np.array([0, 1]),
            "taxonomy": np.array([1, 1]), "success": np.array([True, False]), "depth_m": np.array([0.01, 0.01]),
            "hand_pos_m": np.array([[0.0, 0.0, 0.1], [0.1, 0.0, 0.1]]),
            "hand_quat_wxyz": np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]), "joints_rad": np.ones((2, 20))}


def test_registration_takes_the_nearest_success_within_2cm():
    assert RADIUS_M == 0.02
    partial = np.array([[0.015, 0.0, 0.0], [0.025, 0.0, 0.0], [0.1, 0.0, 0.0]])
    pos = np.array([0.0, 0.0, 0.0])
    reg = register(partial, pos, np.array([1.0, 0, 0, 0]), _ann())
    assert reg["graspable"][:, 1].tolist() == [True, False, False]  # 1.5 cm yes, 2.5 cm no, failures never
    assert not reg["graspable"][:, [0, 2, 3, 4]].any()
    assert np.allclose(reg["hand_pos_m"][0, 1], [0.0, 0.0, 0.1]) and np.isnan(reg["joints_rad"][1, 1]).all()
    # moved object: the grasps move with it (object pose applied)
    q = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])  # 90 deg about z
    reg2 = register(np.array([[0.5, 0.015, 0.0]]), np.array([0.5, 0.0, 0.0]), q, _ann())
    assert reg2["graspable"][0, 1] and np.allclose(reg2["hand_pos_m"][0, 1], [0.5, 0.0, 0.1])
    assert np.allclose(reg2["hand_quat_wxyz"][0, 1], q)


@pytest.mark.sim
def test_views_are_partial_clouds_on_the_object():
    from handoverkit.sim.procedural_objects import novel_objects

    box = next(o for o in novel_objects() if o.category == "box")
    clouds = render_partial_clouds(box, np.zeros(3), np.array([1.0, 0, 0, 0]), np.random.default_rng(0))
    assert len(clouds) == 4
    for c in clouds:
        assert len(c) > 100
        assert np.all(np.abs(c) <= np.array(box.size_m) / 2 + 2e-3)  # on the box, nothing else
        # a single view sees at most three of the six faces (edge points aside)
        on_face = [np.isclose(s * c[:, k], box.size_m[k] / 2, atol=2e-3).mean() > 0.05 for k in range(3) for s in (1, -1)]
        assert sum(on_face) <= 3


TINY = DexDataConfig(objects=2, views=1, seed=0, annotation=AnnotationConfig(
    points=1, depths_m=(0.01,), rotations=1, taxonomies=("large-wrap",)))


@pytest.mark.sim
def test_generate_writes_shards_and_resume_keeps_them(tmp_path):
    m = generate(tmp_path, TINY, progress=False)
    assert m["objects_done"] == 2 and m["attempts"] == 2 and m["clouds"] == 8
    first = shard_path(tmp_path, 0)
    stamp = first.stat().st_mtime_ns
    shard_path(tmp_path, 1).unlink()
    m2 = generate(tmp_path, TINY, progress=False)
    assert first.stat().st_mtime_ns == stamp and shard_path(tmp_path, 1).exists()
    assert m2["objects_done"] == 2 and json.loads((tmp_path / "manifest.json").read_text())["attempts"] == 2
    with np.load(first) as z:
        assert z["view_graspable"].shape == (4, 1024, 5) and z["view_points_m"].shape == (4, 1024, 3)
    # a complete data set asked for again (a training preset does) keeps the manifest of the run that made it
    made = (tmp_path / "manifest.json").read_text()
    assert generate(tmp_path, TINY, jobs=2, progress=False) == json.loads(made)
    assert (tmp_path / "manifest.json").read_text() == made


def _cli(argv):
    from handoverkit.cli.dex_dataset_cmd import add_dexterous_dataset_parser

    p = argparse.ArgumentParser()
    add_dexterous_dataset_parser(p.add_subparsers(dest="cmd", required=True))
    args = p.parse_args(["dexterous", *argv])
    return args.func(args)


@pytest.mark.parametrize("argv,needle", [
    (["--objects", "0"], "--objects must be in"), (["--objects", "1", "--jobs", "0"], "--jobs"),
    (["--objects", "1", "--taxonomies", "fist"], "unknown grasp taxonomy"),
    (["--objects", "1", "--depths", "a,b"], "--depths"), (["--objects", "16", "--split", "novel"], "novel"),
])
def test_cli_bad_options_are_one_line_errors(argv, needle, tmp_path, capsys):
    assert _cli([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
