"""What a new user meets first: labelled listings, reasons on the console, a quiet console."""
import subprocess
import sys

import pytest

from handoverkit.cli.main import main


def test_scene_list_labels_camera_names_and_camera_models(capsys):
    assert main(["scene", "list"]) == 0
    out = capsys.readouterr().out
    assert "palm-kinect (kinect-v1)" in out and "camera models:" in out and "--camera takes a camera NAME" in out


@pytest.mark.episode
@pytest.mark.sim
def test_an_episode_prints_its_reason_and_no_native_library_chatter(tmp_path):
    res = subprocess.run([sys.executable, "-m", "handoverkit.cli.main", "episode", "open-palm-golf-ball",
                          "--policy", "soft-open-palm", "--episodes", "1", "--max-sim-s", "0.5",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "timeout (no outcome after 0 simulated seconds" in res.stderr + res.stdout
    for chatter in ("W0000", "INFO: Created TensorFlow Lite", "absl::InitializeLog"):
        assert chatter not in res.stderr, res.stderr


def test_a_plugin_file_registers_a_pipeline_the_cli_then_lists(tmp_path, capsys, isolated_registries):
    plugin = tmp_path / "my_pipelines.py"
    plugin.write_text(
        "from handoverkit.pipelines.registry import register_pipeline\n"
        "from handoverkit.pipelines.soft_open_palm import SoftHandoverConfig, SoftOpenPalm\n"
        "class Gentle(SoftOpenPalm):\n"
        "    name = 'gentle-soft-palm'\n"
        "register_pipeline(Gentle, SoftHandoverConfig, 'the soft pipeline, registered by a plugin')\n")
    assert main(["--plugin", str(plugin), "pipeline", "list"]) == 0
    assert "gentle-soft-palm" in capsys.readouterr().out
    assert main(["--plugin", str(tmp_path / "missing.py"), "pipeline", "list"]) == 2
    err = capsys.readouterr().err
    assert "missing.py" in err and err.count("\n") == 1
