import argparse
import json

import pytest

from handoverkit.cli.train_cmd import add_parser


def _run(argv):
    p = argparse.ArgumentParser(prog="handoverkit")
    add_parser(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(["train", "ahg-net", *argv])
    return args.func(args)


@pytest.fixture(autouse=True)
def _one_thread():
    import torch

    torch.set_num_threads(1)


def test_train_ahg_net_trains_and_records_its_command(tmp_path):
    from handoverkit.learning.ahg.synthetic import write_synthetic

    data = write_synthetic(tmp_path / "syn", 12, seed=1, shard_size=6)
    val = write_synthetic(tmp_path / "val", 4, seed=2)
    out = tmp_path / "w" / "net.pt"
    assert _run(["--data", str(data), "--data-only", "--val-data", str(val), "--epochs", "1", "--batch-size", "4",
                 "--out", str(out)]) == 0
    side = json.loads(out.with_suffix(".pt.json").read_text())
    assert side["command"].startswith("handoverkit train ahg-net --data ")
    assert "--val-data" in side["command"] and "--epochs 1" in side["command"] and "--data-only" in side["command"]
    assert side["train_samples"] == 12 and side["val_samples"] == 4  # validation on the other folder, all of it
    from handoverkit.learning.ahg.predict import load_model

    assert load_model(out).config.taxonomies[0] == "parallel_extension"


def test_bad_options_are_one_line_errors(tmp_path, capsys):
    assert _run(["--data", str(tmp_path / "missing"), "--out", str(tmp_path / "x.pt")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handoverkit: error:") and "manifest.json" in err and "\n" not in err
    assert _run(["--epochs", "0"]) == 2
    assert "epochs" in capsys.readouterr().err
