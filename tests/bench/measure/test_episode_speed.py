import importlib.util
from pathlib import Path

import pytest

from handoverkit.bench.measure.episode_speed import measure_episode_speed
from handoverkit.core.errors import ConfigError

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "bench_episode_speed.py"


@pytest.mark.episode
@pytest.mark.sim
def test_episodes_are_timed_per_pipeline():
    seen = []
    result = measure_episode_speed(["oracle-parallel-jaw"], episodes=2, suite="smoke", max_sim_s=0.3,
                                   on_episode=lambda p, i, n: seen.append((p, i, n)))
    assert seen == [("oracle-parallel-jaw", 1, 2), ("oracle-parallel-jaw", 2, 2)]
    (row,) = result.rows
    assert row.episodes == 2 and sum(row.statuses.values()) == 2
    assert row.sim_s == pytest.approx(0.6, abs=0.02)  # cut short at 0.3 s each
    assert row.wall_s > 0 and row.ratio == pytest.approx(row.wall_s / row.sim_s)
    lines = result.summary_lines()
    assert lines[0].startswith("machine: ") and "serial, no video" in lines[1]
    assert lines[-1].startswith("| oracle-parallel-jaw | 2 | 0.6 |")


def test_bad_requests_are_config_errors():
    with pytest.raises(ConfigError, match="at least 1"):
        measure_episode_speed(["oracle-parallel-jaw"], episodes=0)
    with pytest.raises(ConfigError, match="no pipeline"):
        measure_episode_speed([])


def test_script_reports_an_unknown_pipeline_in_one_line(capsys):
    spec = importlib.util.spec_from_file_location("bench_episode_speed_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--pipelines", "no-such-pipeline", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "no-such-pipeline" in err and len(err.strip().splitlines()) == 1
