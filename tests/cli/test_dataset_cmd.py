"""`handoverkit dataset hanet`: a tiny run, resuming, and one-line errors for bad options."""
import argparse
import json

import pytest

from handoverkit.cli.dataset_cmd import add_dataset_parser


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="handoverkit")
    add_dataset_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


@pytest.mark.sim
def test_a_tiny_run_writes_the_site_and_a_rerun_keeps_it(tmp_path, capsys):
    out = tmp_path / "office"
    argv = ["dataset", "hanet", "--site", "office", "--out", str(out), "--images", "1", "--size-px", "32x24", "--quiet"]
    assert _run(argv) == 0
    summary = capsys.readouterr().out
    assert "office: 1 images (32x24)" in summary and "images/min" in summary
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["count"] == 1 and manifest["size_px"] == [24, 32]
    shard = out / "shard_000.npz"
    mtime = shard.stat().st_mtime_ns
    assert _run(argv) == 0  # nothing missing: the shard is kept as it is
    assert shard.stat().st_mtime_ns == mtime


@pytest.mark.parametrize("extra, match", [
    (["--site", "kitchen"], "unknown site 'kitchen'; accepted: office, medbed"),
    (["--site", "office", "--size-px", "160x160"], "4:3"),
    (["--site", "office", "--size-px", "huge"], "WIDTHxHEIGHT"),
    (["--site", "office", "--images", "0"], "images must be"),
    (["--site", "office", "--jobs", "0"], "--jobs must be in [1, 64]"),
])
def test_bad_options_give_one_line_errors(tmp_path, capsys, extra, match):
    assert _run(["dataset", "hanet", "--out", str(tmp_path / "x"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("handoverkit: error: ") and match in err and err.count("\n") == 1
    assert not (tmp_path / "x" / "shard_000.npz").exists()
