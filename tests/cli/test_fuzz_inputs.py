"""Bad input, fuzzed (issue 14, section 4): every file and folder the command line reads, broken
in one way at a time (tests/cli/fuzz_cases.py), gets a one-line error that names what is wrong,
exit status 2, no traceback, and leaves what is already on disk as it was."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from fuzz_cases import CASES, OUT, Case

from handoverkit.cli.main import main

SENTINELS = ("keep.txt", "keep.json", "keep.npy", "keep.png")


def _snapshot(root: Path) -> dict[str, tuple[bytes, int]]:
    return {str(p.relative_to(root)): (p.read_bytes(), p.stat().st_mtime_ns) for p in root.rglob("*") if p.is_file()}


def _prepare(case: Case, tmp: Path) -> list[str]:
    (tmp / OUT).mkdir()
    for name in SENTINELS:  # outputs named by the cases already exist: a failed run must not touch them
        (tmp / OUT / name).write_bytes(f"kept by the user: {name}\n".encode())
    return case.build(tmp)


def _check_error(case: Case, err: str) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"{case.id}: expected one line on stderr, got:\n{err}"
    line = lines[0]
    assert line.startswith(("error: ", "handoverkit: error: ")), line
    assert "Traceback" not in err
    missing = [word for word in case.expect if word not in line.lower()]
    assert not missing, f"{case.id}: {line!r} does not name {missing}"


def test_there_are_at_least_a_hundred_cases_with_unique_names():
    assert len(CASES) >= 100
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id) for c in CASES])
def test_bad_input_is_one_line_and_keeps_what_is_on_disk(case: Case, tmp_path: Path, capsys):
    argv = _prepare(case, tmp_path)
    before = _snapshot(tmp_path)
    capsys.readouterr()
    code = main(argv)
    err = capsys.readouterr().err
    assert code == case.code, f"{case.id}: exit {code}, stderr {err!r}"
    _check_error(case, err)
    after = _snapshot(tmp_path)
    changed = [name for name, (data, mtime) in before.items() if after.get(name) != (data, mtime)]
    assert not changed, f"{case.id}: changed or removed {changed}"


# A few through the console, as a user runs them: nothing but the one line reaches stderr, not
# even what OpenCV or libpng print on their own for a corrupt image. The console adds nothing but
# that to what the in-process test above checks for every case, so it runs the readers that hand
# bytes to a C decoder (a recorded frame, a depth PNG), one plain-Python reader and a plugin import.
SUBPROCESS = ["recorded-color-truncated", "affordance-depth-png-binary", "robot-file-not-toml", "plugin-syntax-error"]


@pytest.mark.parametrize("name", SUBPROCESS)
def test_from_the_console_stderr_is_the_one_line(name: str, tmp_path: Path):
    case = next(c for c in CASES if c.id == name)
    argv = _prepare(case, tmp_path)
    before = _snapshot(tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}  # as a user runs it
    r = subprocess.run([sys.executable, "-m", "handoverkit.cli.main", *argv], capture_output=True, text=True,
                       timeout=120, env=env)
    assert r.returncode == case.code, r.stderr
    _check_error(case, r.stderr)
    assert {k: v for k, v in _snapshot(tmp_path).items() if k in before} == before


# Frames of a robot recording are read mid-replay, when the pipeline asks for them: a damaged one
# is still a SensorError naming the file.
@pytest.mark.parametrize("damage", ["truncated", "text", "no-rgb", "bad-intrinsics"])
@pytest.mark.parametrize("source", ["camera", "laser"])
def test_a_damaged_recorded_frame_is_a_sensor_error_naming_it(tmp_path: Path, source: str, damage: str):
    import numpy as np
    from fuzz_cases import _recording

    from handoverkit.control.robots.recorded import RecordedRobot
    from handoverkit.core.errors import SensorError

    name = f"00000_{'front' if source == 'camera' else 'laser'}.npz"
    folder = _recording(tmp_path, lambda m: m.update(frames=[{source: m["cameras"][0] if source == "camera" else "laser",
                                                               "file": name}], has_laser=source == "laser"))
    path = folder / "frames" / name
    arrays = ({"rgb": np.zeros((4, 4, 3), np.uint8), "depth_m": np.zeros((4, 4), np.float32), "timestamp_s": 0.0,
               "intrinsics": np.array([4, 4, 2, 2, 2, 2.0]), "T_world_camera": np.array([0, 0, 1, 1, 0, 0, 0.0])}
              if source == "camera" else
              {"angles_rad": np.zeros(3), "ranges_m": np.ones(3), "timestamp_s": 0.0, "range_limits_m": np.array([0.1, 5]),
               "T_world_scanner": np.array([0, 0, 1, 1, 0, 0, 0.0])})
    if damage == "no-rgb":
        arrays.pop("rgb" if source == "camera" else "ranges_m")
    if damage == "bad-intrinsics":
        arrays["intrinsics" if source == "camera" else "range_limits_m"] = np.array([1.0])
    np.savez_compressed(path, **arrays)
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[:50])
    elif damage == "text":
        path.write_text("not a frame")
    robot = RecordedRobot(folder)
    with pytest.raises(SensorError, match=name):
        robot.camera("front").read() if source == "camera" else robot.laser_scan()


def test_a_recording_that_ends_before_any_perception_replays(tmp_path: Path, capsys):
    from fuzz_cases import _recording

    assert main(["replay", str(_recording(tmp_path))]) in (0, 1)
    assert "Traceback" not in capsys.readouterr().err
