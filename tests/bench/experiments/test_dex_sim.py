import json

import numpy as np
import pytest

from handoverkit.bench.experiments.dex_sim import SEED_TABLE1, main, nearest_taxonomy
from handoverkit.learning.dex_data.taxonomy import TAXONOMIES

TINY = ["--model", "ahg-small", "--split", "novel", "--objects-limit", "1", "--views", "1", "--top-k", "1",
        "--hold-s", "0.2"]


@pytest.fixture(autouse=True)
def _one_thread():
    import torch

    torch.set_num_threads(1)


def _lines(out):
    return [json.loads(s) for s in (out / "grasps.jsonl").read_text().splitlines()]


@pytest.mark.sim
def test_tiny_run_writes_one_line_per_grasp_and_resumes(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*TINY, "--out", str(out)]) == 0
    rows = _lines(out)
    # one novel object (the ball), one view, the best grasp of each of the five taxonomies
    assert len(rows) == 5 and {r["taxonomy"] for r in rows} == set(SEED_TABLE1) - {"all"}
    for r in rows:
        assert r["object"] == "novel-ball" and r["rank"] == 0 and r["split"] == "novel"
        assert isinstance(r["success"], bool) and r["penetration_m"] >= 0
        assert r["reason"] in ("held", "penetration", "no-contact") or r["reason"].startswith("slipped")
        assert r["success"] == (r["reason"] == "held")
    assert sum(r["overall_rank"] == 0 for r in rows) == 1  # the w/o taxonomy ranking's best of all pairs
    report = (out / "report.md").read_text()
    assert "| pen pinch |" in report and "89.21" in report and "all (w/o taxonomy ranking)" in report
    # a rerun finds every grasp done: nothing simulated again, nothing appended
    assert main([*TINY, "--out", str(out)]) == 0
    assert len(_lines(out)) == 5
    # a line cut by a crash is ignored and that grasp runs again
    text = (out / "grasps.jsonl").read_text().splitlines()
    (out / "grasps.jsonl").write_text("\n".join(text[:-1]) + "\n" + text[-1][:20])
    assert main([*TINY, "--out", str(out)]) == 0
    assert len([s for s in (out / "grasps.jsonl").read_text().splitlines() if s.endswith("}")]) == 5


@pytest.mark.sim
def test_user_mesh_is_scaled_and_evaluated(tmp_path, monkeypatch):
    import trimesh

    monkeypatch.setenv("HANDOVERKIT_CACHE_DIR", str(tmp_path / "cache"))
    trimesh.creation.box(extents=(60, 50, 40)).export(tmp_path / "brick.stl")  # millimetres, as CAD gives
    out = tmp_path / "run"
    assert main([*TINY[:2], "--objects", str(tmp_path / "brick.stl"), "--size-m", "0.07", "--views", "1",
                 "--top-k", "1", "--hold-s", "0.2", "--out", str(out)]) == 0
    rows = _lines(out)
    assert len(rows) == 5 and {r["object"] for r in rows} == {"brick"} and {r["split"] for r in rows} == {"user"}


@pytest.mark.parametrize("args,needle", [
    (["--objects", "/nonexistent/meshes"], "does not exist"),
    (["--size-m", "3"], "--size-m"),
    (["--views", "0"], "--views"),
    (["--model", "no-such-weights"], "not found"),
])
def test_bad_options_are_one_line_errors(tmp_path, capsys, args, needle):
    assert main([*TINY[:2], *args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handoverkit: error:") and needle in err and "\n" not in err


def test_bad_mesh_file_is_one_line_error(tmp_path, capsys):
    (tmp_path / "broken.obj").write_text("this is no mesh\n")
    assert main([*TINY[:2], "--objects", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handoverkit: error:") and "broken.obj" in err and "\n" not in err
    (tmp_path / "broken.obj").unlink()
    assert main([*TINY[:2], "--objects", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "no .obj or .stl" in capsys.readouterr().err


def test_nearest_taxonomy_follows_the_joint_path():
    for t in TAXONOMIES:
        mid = 0.5 * (t.initial + t.final)
        assert nearest_taxonomy(mid + 0.01, TAXONOMIES).name == t.name
    assert nearest_taxonomy(np.asarray(TAXONOMIES[1].final), TAXONOMIES).name == TAXONOMIES[1].name


@pytest.mark.sim
def test_random_baseline_and_another_model_share_an_out_folder(tmp_path):
    out = tmp_path / "run"
    assert main([*TINY, "--out", str(out)]) == 0
    assert main(["--model", "random", *TINY[2:], "--out", str(out)]) == 0
    rows = _lines(out)
    assert len(rows) == 10 and {r["model"] for r in rows} == {"ahg-small", "random"}
    assert "Model: random" in (out / "report.md").read_text()
