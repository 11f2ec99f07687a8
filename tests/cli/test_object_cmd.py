"""`handoverkit object add / show` and `--object OBJECT.json` in scene render and episode, on a
mesh made here as a public data set's would be: +y up and not watertight (issue 32, item 2)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from handoverkit.cli.main import main
from handoverkit.sim.objects import OBJECTS


@pytest.fixture(scope="module")
def _module_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(autouse=True)
def _isolated(monkeypatch, _module_cache):
    """Objects registered here stay here; decompositions are cached in this module's folder, so the
    tests that add the same tube decompose it once (the cache is keyed by the mesh's contents)."""
    import handoverkit.plugins as plugins
    import handoverkit.sim.object_files as object_files

    monkeypatch.setattr(OBJECTS, "_entries", dict(OBJECTS._entries))
    monkeypatch.setattr(object_files, "_REGISTERED", {})
    monkeypatch.setattr(plugins, "_LOADED", dict(plugins._LOADED))
    monkeypatch.setenv("HANDOVERKIT_CACHE_DIR", str(_module_cache))


def open_tube_y_up(path: Path) -> Path:
    """A cylinder (6 cm across, 10 cm long) without its caps, its axis along y."""
    import trimesh

    tube = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=24)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.5)
    tube.remove_unreferenced_vertices()
    tube.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    tube.export(path)
    return path


@pytest.fixture
def tube_file(tmp_path, capsys) -> Path:
    (tmp_path / "meshes").mkdir()
    mesh = open_tube_y_up(tmp_path / "meshes" / "Tube.obj")
    out = tmp_path / "objects" / "tube.json"
    assert main(["object", "add", str(mesh), "--name", "my-tube", "--up-axis", "+y", "--density", "500",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "6.0 x 6.0 x 10.0 cm" in text and "not watertight" in text and "convex hull" in text
    return out


def test_object_add_writes_a_file_with_relative_paths_and_show_reads_it(tube_file, capsys):
    doc = json.loads(tube_file.read_text())
    assert doc == {"format": "handoverkit-object/1", "mesh": "../meshes/Tube.obj", "name": "my-tube", "up_axis": "+y",
                   "density_kg_m3": 500.0, "affordance": "grasp"}
    assert main(["object", "show", str(tube_file)]) == 0
    out = capsys.readouterr().out
    assert "my-tube (mesh), 6.0 x 6.0 x 10.0 cm" in out and "parts: grasp: my-tube" in out
    assert "check: not watertight" in out and "convex pieces collide" in out


def test_two_part_object_file_keeps_each_parts_label(tmp_path, capsys):
    import trimesh

    from handoverkit.sim.object_files import load_object_file

    # in centimetres, one frame: a handle along -x, a head across it at +x
    trimesh.creation.box(extents=(20.0, 2.5, 2.0), transform=trimesh.transformations.translation_matrix(
        (-10.0, 0.0, 0.0))).export(tmp_path / "handle.obj")
    trimesh.creation.box(extents=(3.0, 8.0, 2.8), transform=trimesh.transformations.translation_matrix(
        (1.5, 0.0, 0.0))).export(tmp_path / "head.obj")
    out = tmp_path / "hammer.json"
    assert main(["object", "add", "--part", f"{tmp_path / 'handle.obj'}=grasp", "--part", f"{tmp_path / 'head.obj'}=pound",
                 "--scale", "0.01", "--category", "hammer", "--mass-kg", "0.45", "--name", "my-hammer",
                 "--out", str(out)]) == 0
    assert "parts: grasp: handle; pound: head" in capsys.readouterr().out
    model = load_object_file(out).model
    assert model.category == "hammer" and model.mass_kg == pytest.approx(0.45)
    assert {p.affordance.value for p in model.parts if p.collides} == {"grasp", "pound"}


def test_millimetres_are_refused_naming_the_flags(tmp_path, capsys):
    import trimesh

    trimesh.creation.box(extents=(40.0, 60.0, 100.0)).export(tmp_path / "brick.stl")
    assert main(["object", "add", str(tmp_path / "brick.stl"), "--out", str(tmp_path / "b.json")]) == 2
    err = capsys.readouterr().err
    assert "brick.stl" in err and "--size-m" in err and "--scale" in err
    assert not (tmp_path / "b.json").exists()


@pytest.mark.sim
def test_scene_render_takes_the_object_file_and_names_the_renders_after_it(tube_file, tmp_path, capsys):
    out = tmp_path / "renders"
    assert main(["scene", "render", "pinch-banana", "--object", str(tube_file), "--camera", "front",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        f"pinch-banana-my-tube_front_{k}.png" for k in ("color", "depth", "segmentation")]


@pytest.mark.sim
@pytest.mark.episode
def test_one_short_episode_with_the_object_file(tube_file, tmp_path, capsys):
    out = tmp_path / "ep"
    assert main(["episode", "pinch-banana", "--object", str(tube_file), "--episodes", "1", "--max-sim-s", "3",
                 "--out", str(out)]) == 0
    (line,) = (out / "episodes.jsonl").read_text().splitlines()
    outcome = json.loads(line)
    assert outcome["scene"] == "pinch-banana" and outcome["metrics"]["object"] == "my-tube"


def test_an_object_file_named_without_a_folder_is_a_file_not_a_module(tube_file, monkeypatch, isolated_registries):
    """`--object tube.json` from the folder that holds it, as a user types it."""
    from handoverkit.cli.scene_options import object_name

    monkeypatch.chdir(tube_file.parent)
    assert object_name("tube.json") == "my-tube"


def test_an_object_named_like_a_built_in_one_is_refused_at_add(tmp_path, capsys):
    import trimesh

    trimesh.creation.box(extents=(0.04, 0.06, 0.1)).export(tmp_path / "box.stl")
    assert main(["object", "add", str(tmp_path / "box.stl"), "--out", str(tmp_path / "b.json")]) == 2
    err = capsys.readouterr().err
    assert "'box', the name of a built-in object" in err and "--name" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "b.json").exists()


def test_object_add_takes_a_colour_and_refuses_one_out_of_range(tmp_path, capsys):
    from handoverkit.sim.object_files import load_object_file

    mesh = open_tube_y_up(tmp_path / "tube.obj")
    out = tmp_path / "yellow.json"
    assert main(["object", "add", str(mesh), "--up-axis", "+y", "--rgba", "0.95", "0.8", "0.2", "1", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["rgba"] == [0.95, 0.8, 0.2, 1.0]
    assert load_object_file(out).model.rgba == (0.95, 0.8, 0.2, 1.0)
    capsys.readouterr()
    assert main(["object", "add", str(mesh), "--rgba", "1", "2", "0", "1", "--out", str(tmp_path / "bad.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert "tube.obj" in err and "--rgba must be 4 numbers in [0, 1]" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "bad.json").exists()


def test_bench_lists_and_names_the_object_file_it_runs_with(tube_file, tmp_path, monkeypatch, capsys, fake_batch):
    """The suite's scene names name their own objects: each line and the leaderboard say the user's."""
    monkeypatch.chdir(tmp_path)
    args = ["bench", "--object", str(tube_file), "--pipelines", "fed-hanet-mv,r2h-rule", "--seeds", "1"]
    assert main([*args, "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "runs/bench/smoke-object-my-tube/episodes.jsonl" in lines[0]
    episodes = [ln for ln in lines if " seed 0" in ln]
    assert len(episodes) == 3 and all(ln.endswith("(object my-tube)") for ln in episodes)
    assert main(args) == 0  # the batch runner is fake_batch's: no episode runs
    out = capsys.readouterr().out
    assert "parallel-jaw/banana/pinch/frontal/fed-hanet-mv/0: success (object my-tube)" in out
    board = (tmp_path / "runs" / "bench" / "smoke-object-my-tube" / "leaderboard.md").read_text()
    assert board.startswith("# handoverkit bench, suite smoke, with object my-tube\n")
    assert {j.spec.scene.object for j in fake_batch} == {"my-tube"}


@pytest.mark.sim
@pytest.mark.episode
def test_a_short_demo_with_the_object_file_shows_it_in_the_report(tmp_path, monkeypatch, capsys):
    """`demo --object FILE.json` as a user runs it (the default scene), cut to 1.5 simulated s."""
    from functools import partial

    import imageio.v3 as iio

    import handoverkit.bench.demo as demo

    monkeypatch.setattr(demo, "EpisodeSpec", partial(demo.EpisodeSpec, max_sim_s=1.5))
    mesh = open_tube_y_up(tmp_path / "tube.obj")
    magenta = tmp_path / "magenta.json"
    assert main(["object", "add", str(mesh), "--name", "magenta-tube", "--up-axis", "+y", "--rgba", "1", "0", "1", "1",
                 "--out", str(magenta)]) == 0
    out = tmp_path / "demo"
    assert main(["demo", "--object", str(magenta), "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "object magenta-tube, the giver's open-palm hold" in text
    (first, *_) = sorted((out / "images").glob("*.png"))
    image = iio.imread(first)
    front = image[:, : image.shape[1] // 4].astype(int)  # the scene camera's colour
    shown = (front[..., 0] > 150) & (front[..., 2] > 150) & (front[..., 1] < 100)
    assert shown.sum() > 100, "the report's picture does not show the object"
    outcome = json.loads((out / "outcome.json").read_text())
    assert outcome["metrics"]["object"] == "magenta-tube" and outcome["status"] != "object_drop"
