import importlib.util
from pathlib import Path

import pytest

from handoverkit.bench.measure import sim_speed
from handoverkit.bench.measure.sim_speed import FRAME_PERIOD_MS, RENDER_PARTS, measure_sim_speed, percentiles_ms
from handoverkit.core.errors import ConfigError

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "bench_sim.py"


def load_script():
    spec = importlib.util.spec_from_file_location("bench_sim_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def result():
    return measure_sim_speed("pinch-banana", seconds=0.02, frames=2)


@pytest.mark.sim
def test_physics_and_rendering_are_timed(result):
    assert result.steps == int(0.02 / result.timestep_s) > 0
    assert result.real_time_factor > 0 and result.build_s > 0
    assert (result.width_px, result.height_px, result.camera) == (640, 480, "front")
    assert tuple(result.render_ms) == RENDER_PARTS
    for med, p95 in result.render_ms.values():
        assert isinstance(med, float) and 0 < med <= p95
    assert result.bodies > 0 and result.geoms > 0 and result.dofs > 0 and result.actuators > 0


@pytest.mark.sim
def test_summary_lines(result):
    lines = result.summary_lines()
    assert len(lines) == 4 + len(RENDER_PARTS)
    assert lines[0].startswith("machine: ") and "MuJoCo" in lines[0]
    assert lines[1].startswith("scene pinch-banana: ") and "timestep 2.0 ms" in lines[1]
    assert lines[2].startswith(f"physics: {result.steps} steps, real-time factor ")
    assert lines[3] == ("rendering 640x480 from 'front' (realsense-d435), 2 frames, median / p95 ms, "
                        "ratio to a 30 Hz frame period:")
    med = result.render_ms["colour"][0]
    assert lines[4] == f"  {'colour':36s} {med:7.1f} / {result.render_ms['colour'][1]:7.1f} ms   {med / FRAME_PERIOD_MS:5.2f}x"


def test_percentiles_are_in_milliseconds():
    assert percentiles_ms([0.001, 0.002, 0.003]) == pytest.approx((2.0, 2.9))


def test_refuses_empty_measurements():
    with pytest.raises(ConfigError):
        measure_sim_speed(seconds=0.0)


@pytest.mark.sim
def test_the_script_prints_the_summary(result, monkeypatch, capsys):
    script = load_script()
    calls = []
    monkeypatch.setattr(script, "measure_sim_speed", lambda *a: calls.append(a) or result)
    assert script.main(["--scene", "pinch-banana", "--seconds", "0.5", "--frames", "3"]) == 0
    assert calls == [("pinch-banana", 0.5, 3)]
    assert capsys.readouterr().out == "\n".join(result.summary_lines()) + "\n"


def test_the_script_reports_bad_arguments(capsys):
    script = load_script()
    assert script.main(["--frames", "0"]) == 2
    assert "--frames at least 1" in capsys.readouterr().err
    assert script.main(["--scene", "no-such-scene"]) == 2
    assert "error: unknown scene 'no-such-scene'" in capsys.readouterr().err


def test_the_module_keeps_the_scripts_description():
    assert sim_speed.__doc__.splitlines()[0] == load_script().__doc__.splitlines()[0]
