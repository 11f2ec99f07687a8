"""`robot check` and `robot template`: exit 0/2/3 and one stderr line, never a traceback.

Only a loopback address (127.0.0.9, where nothing listens) is ever connected to.
"""
import argparse
import sys
import threading
from pathlib import Path

import pytest

from handoverkit.cli import robot_cmd
from handoverkit.cli.robot_cmd import TEMPLATE, add_robot_parser
from handoverkit.control.robots.config import parse_robot_file
from handoverkit.core.errors import RobotConnectionError

LOOPBACK = "127.0.0.9"


def _run(*argv: str) -> int:
    p = argparse.ArgumentParser(prog="handoverkit")
    sub = p.add_subparsers(dest="command", required=True)
    add_robot_parser(sub)
    args = p.parse_args(list(argv))
    return args.func(args)


def _robot_file(tmp_path, text: str = TEMPLATE, **replace: str):
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "robot.toml"
    path.write_text(text.replace("172.16.0.2", LOOPBACK))
    return path


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("handoverkit: error: ") and "Traceback" not in err
    return lines[0]


def test_the_template_is_a_valid_robot_file(capsys):
    assert _run("robot", "template") == 0
    config = parse_robot_file(capsys.readouterr().out, "template")
    assert config.backend == "franka" and [c.name for c in config.cameras] == ["front"]
    assert config.limits.contact_force_limit_n == 140.0


@pytest.mark.parametrize("backend, module, vendor", [("franka", "franky", "Franka"), ("ur", "rtde_control", "UR")])
def test_check_of_an_unreachable_robot_exits_3_naming_the_address(tmp_path, capfd, backend, module, vendor):
    pytest.importorskip(module)
    path = _robot_file(tmp_path, **{'backend = "franka"': f'backend = "{backend}"'})
    assert _run("robot", "check", str(path)) == 3
    out, err = capfd.readouterr()
    assert _one_error_line(err).startswith(f"handoverkit: error: cannot reach the {vendor} at {LOOPBACK}: ")
    assert out == ""


@pytest.mark.parametrize("replace, field", [
    ({'serial = "000000000000"': "serial = 12"}, "cameras[0].serial: expected a string, got 12"),
    ({'kind = "parallel_jaw"': 'kind = "claw"'}, "effector.kind: unknown value 'claw'"),
    ({"max_speed_mps = 0.25": "max_speed_mps = nan"}, "limits.max_speed_mps: expected a finite number"),
    ({'backend = "franka"': 'backend = "kuka"'}, "backend: unknown value 'kuka'; accepted: franka, ur, sim"),
    ({'backend = "franka"': 'backend = "sim"'}, "backend: a 'sim' robot is built from a scene"),
    ({'kind = "parallel_jaw"': 'kind = "soft"'}, "effector.kind: the Franka driver drives a Franka Hand"),
    ({"[task]": "[job]"}, "task: missing"),
])
def test_check_of_a_malformed_file_exits_2_naming_the_field(tmp_path, capsys, replace, field):
    path = _robot_file(tmp_path, **replace)
    assert _run("robot", "check", str(path)) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"{path}: " in line and field in line, line


@pytest.mark.parametrize("argv, expected", [
    (["robot", "check", "/no/such/robot.toml"], "/no/such/robot.toml: no such file"),
    (["robot", "check", "ROBOT", "--timeout-s", "0"], "--timeout-s must be a positive number of seconds"),
])
def test_check_of_a_missing_file_or_bad_option_exits_2(capsys, argv, expected):
    assert _run(*argv) == 2
    assert expected in _one_error_line(capsys.readouterr().err)


def test_check_gives_up_after_the_timeout_when_nothing_answers(tmp_path, capfd, monkeypatch):
    release = threading.Event()

    def no_answer(config):  # stands in for the network only: a connect that hangs, then fails
        release.wait(10.0)
        raise RobotConnectionError("late")

    monkeypatch.setattr(robot_cmd, "connect", no_answer)
    try:
        assert _run("robot", "check", str(_robot_file(tmp_path)), "--timeout-s", "0.2") == 3
    finally:
        release.set()
    line = _one_error_line(capfd.readouterr().err)
    assert line == f"handoverkit: error: cannot reach the Franka at {LOOPBACK}: no answer within 0.2 s"


def test_robot_subcommands_have_help(capsys):
    for argv in (["robot", "--help"], ["robot", "check", "--help"], ["robot", "template", "--help"]):
        with pytest.raises(SystemExit) as exc:
            _run(*argv)
        assert exc.value.code == 0
    assert "--timeout-s" in capsys.readouterr().out


def test_a_missing_extra_exits_2_saying_what_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "franky", None)  # as if franky-control were not installed
    assert _run("robot", "check", str(_robot_file(tmp_path))) == 2
    assert "install the extra: pip install 'handoverkit[franka]'" in _one_error_line(capsys.readouterr().err)


def test_the_example_in_the_docs_is_the_template():
    docs = (Path(__file__).parents[2] / "docs" / "robots.md").read_text()
    example = docs.split("```toml\n")[1].split("```")[0]
    assert parse_robot_file(example, "docs") == parse_robot_file(TEMPLATE, "docs")
    assert example in TEMPLATE


@pytest.mark.sim
def test_the_state_report_reads_well_on_the_simulated_robot(capsys):
    """The success path's printing, run on SimRobot (the simulator, not a stand-in for hardware)."""
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import compose
    from handoverkit.sim.world import SimWorld

    robot = SimRobot(SimWorld(build_scene(compose("pinch-banana")), seed=0), camera_noise=False)
    try:
        robot_cmd._report(robot, parse_robot_file(TEMPLATE.replace('"franka"', '"sim"', 1), "robot.toml"))
    finally:
        robot.close()
    out = capsys.readouterr().out
    assert out.startswith("connected: sim-panda (sim backend, robot file robot.toml)\n")
    for line in ("joint positions (rad): [0.000, -0.600, 0.000, -2.300, 0.000, 1.700, 0.785]", "tool pose: position (m) [",
                 "wrist wrench: force (N) [", "contact force (N): 0.00 (limit 140)", "hand parallel-jaw: width 0.0800 m",
                 "  front: found, 640x480"):
        assert line in out, out
