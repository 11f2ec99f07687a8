"""What a new user meets first: labelled listings, reasons on the console, a quiet console."""
import subprocess
import sys

from handoverkit.cli.main import main


def test_scene_list_labels_camera_names_and_camera_models(capsys):
    assert main(["scene", "list"]) == 0
    out = capsys.readouterr().out
    assert "palm-kinect (kinect-v1)" in out and "camera models:" in out and "--camera takes a camera NAME" in out


def test_an_episode_prints_its_reason_and_no_native_library_chatter(tmp_path):
    res = subprocess.run([sys.executable, "-m", "handoverkit.cli.main", "episode", "open-palm-golf-ball",
                          "--policy", "soft-open-palm", "--episodes", "1", "--max-sim-s", "0.5",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "timeout (no outcome after 0 simulated seconds" in res.stderr + res.stdout
    for chatter in ("W0000", "INFO: Created TensorFlow Lite", "absl::InitializeLog"):
        assert chatter not in res.stderr, res.stderr
