"""Fault injection: each fault does what it says to frames, forces and plans, a faulted episode
still ends in one status, and a killed worker is reported and its episode finished."""
import json

import numpy as np
import pytest

from handoverkit.bench.fault_suite import KILL, passed, plan_faults, run_fault_job
from handoverkit.bench.faults import FAULTS, FaultyRobot
from handoverkit.cli.main import main
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import PlanningError, SensorError, UnknownNameError
from handoverkit.core.geometry import Pose


def _frame(t: float, value: float = 1.0) -> RGBDFrame:
    k = CameraIntrinsics(fx_px=100.0, fy_px=100.0, cx_px=32.0, cy_px=24.0, width_px=64, height_px=48)
    return RGBDFrame(rgb=np.full((48, 64, 3), 200, np.uint8), depth_m=np.full((48, 64), value, np.float32),
                     intrinsics=k, T_world_camera=Pose(position_m=(0, 0, 0), quat_wxyz=(1, 0, 0, 0)), timestamp_s=t,
                     camera_name="cam")


def test_frame_faults():
    rng = np.random.default_rng(0)
    drop = FAULTS.get("frame-drop").frame
    outcomes = []
    for i in range(200):
        try:
            drop(_frame(i), rng, {})
            outcomes.append(True)
        except SensorError:
            outcomes.append(False)
    assert 0.2 < 1 - np.mean(outcomes) < 0.4
    holes = FAULTS.get("depth-holes").frame(_frame(0), rng, {})
    assert 0.0 < (holes.depth_m == 0).mean() < 0.9 and np.isfinite(holes.depth_m).all()
    state: dict = {}
    delay = FAULTS.get("frame-delay").frame
    got = [delay(_frame(t), rng, state).timestamp_s for t in np.arange(0, 2, 0.05)]
    assert 0.1 <= got[-1] and 1.95 - got[-1] >= state["delay_s"] - 1e-9 and 1.95 - got[-1] <= state["delay_s"] + 0.05
    shifted = FAULTS.get("wrong-mask").frame(_frame(0), rng, {})
    assert shifted.depth_m.shape == (48, 64)


def test_faulty_robot_biases_the_wrist_and_times_out_plans():
    from handoverkit.control.robots.base import Robot
    from handoverkit.control.robots.fake import FakeRobot

    ft = FaultyRobot(FakeRobot(), FAULTS.get("ft-bias-noise"), seed=3)
    assert isinstance(ft, Robot)  # a Robot itself, not a forwarder by attribute
    readings = np.array([ft.raw_wrist_force_n() for _ in range(400)])
    assert abs(np.linalg.norm(readings.mean(axis=0)) - 3.0) < 0.3 and 0.8 < readings.std(axis=0).mean() < 1.2
    assert ft.name == "fake"  # everything else passes through
    planner = FaultyRobot(FakeRobot(), FAULTS.get("planner-timeout"), seed=3)
    failures = 0
    for _ in range(100):
        try:
            planner.plan_joint_path(np.zeros(7))
        except PlanningError:
            failures += 1
    assert 30 < failures < 70


def test_the_plan_covers_every_fault_and_pipeline():
    jobs = plan_faults(seeds=10)
    assert len(jobs) >= 1000 and len({j.key for j in jobs}) == len(jobs)
    assert {j.fault for j in jobs} == {*FAULTS.names(), KILL}
    assert sum(j.fault == KILL for j in jobs) == 1
    assert not any(FAULTS.get(j.fault).needs_giver and j.scene.config.giver is None for j in jobs if j.fault != KILL)
    with pytest.raises(UnknownNameError):
        plan_faults(faults=["cosmic-ray"])


@pytest.mark.episode
@pytest.mark.sim
def test_a_dropped_frame_is_a_status_not_a_crash():
    job = next(j for j in plan_faults(["fed-hanet-mv"], ["frame-drop"], seeds=1, max_sim_s=6.0))
    record = run_fault_job(job)
    assert record["status"] != "crash", record.get("reason")
    assert passed(record) and record["longest_over_limit_periods"] <= 1


@pytest.mark.episode
@pytest.mark.sim
def test_a_killed_worker_is_reported_and_its_episode_finished(tmp_path):
    out = tmp_path / "f"
    assert main(["bench", "--faults", "--pipelines", "fed-hanet-mv", "--fault", KILL, "--max-sim-s", "3",
                 "--out", str(out)]) == 0
    events = [json.loads(line) for line in (out / "worker_events.jsonl").read_text().splitlines()]
    assert events[0]["event"] == "worker_died" and (out / "killed.marker").exists()
    records = [json.loads(line) for line in (out / "faults.jsonl").read_text().splitlines()]
    assert len(records) == 1 and records[0]["fault"] == KILL and records[0]["status"] != "crash"


def test_the_faulty_robot_takes_every_argument_the_robot_interface_does():
    # A wrapper's method with fewer keywords than the interface crashed every dexterous-ahg
    # episode that planned with a named algorithm (found by `handoverkit bench --faults`).
    import inspect

    from handoverkit.control.robots.base import Robot

    for name, method in vars(FaultyRobot).items():
        if callable(method) and not name.startswith("_") and hasattr(Robot, name):
            wrapped = inspect.signature(getattr(Robot, name)).parameters
            assert list(inspect.signature(method).parameters) == list(wrapped), name
