import importlib.util
from pathlib import Path

import numpy as np
import pytest

from handoverkit.bench.measure.planning_speed import (
    PlanningSpeed,
    handover_target,
    measure_planning_speed,
    random_giver_world,
)
from handoverkit.core.errors import ConfigError

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "bench_planning.py"


def load_script():
    spec = importlib.util.spec_from_file_location("bench_planning_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def result():
    return measure_planning_speed(targets=2, seed=0, progress=False)


@pytest.mark.sim
def test_plans_to_the_asked_number_of_targets(result):
    n = len(result.times_s)
    assert n == 2 and all(isinstance(t, float) and t > 0 for t in result.times_s)
    assert 0 <= result.solved <= n and 0 <= result.searched <= n and result.rejected >= 0
    assert len(result.lengths_rad) == len(result.durations_s) == result.solved
    assert all(length > 0 for length in result.lengths_rad) and all(d > 0 for d in result.durations_s)
    assert len(result.failures) == n - result.solved
    assert result.human_margin_m == pytest.approx(0.05)


@pytest.mark.sim
def test_summary_lines(result):
    lines = result.summary_lines()
    assert lines[0].startswith(f"arm panda, 2 reachable targets ({result.rejected} unreachable or colliding draws replaced")
    assert lines[0].endswith("budget 1.00 s, human margin 5 cm")
    assert lines[1] == f"solved within budget: {result.solved}/2 = {50 * result.solved:.1f}%  (target >= 95%)"
    assert lines[2].startswith("planning time: median ") and lines[2].endswith(
        f"{result.searched} of 2 needed a search (straight line blocked)")
    assert len(lines) == 3 + bool(result.lengths_rad) + len(set(result.failures))


def test_failures_are_listed_once_per_reason():
    r = PlanningSpeed(arm="ur5e", budget_s=0.5, human_margin_m=0.05, times_s=[0.1, 0.2, 0.3], solved=1,
                      searched=3, lengths_rad=[1.0], durations_s=[2.0], failures=["timeout", "timeout"])
    assert r.summary_lines()[-2:] == ["path length (joint space): median 1.00 rad; trajectory duration: median 2.00 s",
                                      "  failed x2: timeout"]


@pytest.mark.sim
def test_targets_are_pre_grasp_poses_pointing_at_the_object():
    rng = np.random.default_rng(3)
    world = None
    while world is None:
        world = random_giver_world(rng, "panda")
    try:
        obj = world.data.xpos[world.object_body]
        for _ in range(5):
            target = handover_target(world, rng)
            offset = obj - np.asarray(target.position_m)
            distance = np.linalg.norm(offset)
            assert 0.12 <= distance <= 0.20
            np.testing.assert_allclose(target.rotation[:, 2], offset / distance, atol=1e-9)  # tool z at the object
    finally:
        world.close()


def test_refuses_no_targets():
    with pytest.raises(ConfigError):
        measure_planning_speed(targets=0)


@pytest.mark.sim
def test_the_script_prints_the_summary(result, monkeypatch, capsys):
    script = load_script()
    calls = []
    monkeypatch.setattr(script, "measure_planning_speed", lambda *a: calls.append(a) or result)
    assert script.main(["--targets", "200", "--arm", "ur5e"]) == 0
    assert calls == [(200, "ur5e", 1.0, 0)]
    assert capsys.readouterr().out == "\n".join(result.summary_lines()) + "\n"
    assert script.main(["--targets", "0"]) == 2
    assert "error: --targets must be at least 1" in capsys.readouterr().err
