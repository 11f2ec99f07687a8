import json
import subprocess
import sys
from pathlib import Path

import pytest

from handoverkit.bench.measure.fingerprints import compare_fingerprints, write_fingerprints
from handoverkit.core.errors import ConfigError

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "episode_fingerprints.py"


@pytest.mark.episode
@pytest.mark.sim
def test_the_same_episodes_twice_give_the_same_fingerprints_and_a_change_shows(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    for out in (a, b):
        assert write_fingerprints(out, ["oracle-parallel-jaw"], episodes=2, suite="smoke", max_sim_s=0.4) == 2
    assert compare_fingerprints(a, b) == []
    lines = b.read_text().splitlines()
    first = json.loads(lines[0])
    first["max_human_force_n"] += 1e-12  # one bit of one force is a different episode
    b.write_text("\n".join([json.dumps(first)] + lines[1:]) + "\n")
    (diff,) = compare_fingerprints(a, b)
    assert diff.endswith("differs in max_human_force_n")
    b.write_text(lines[0] + "\n")
    assert compare_fingerprints(a, b) == [f"{json.loads(lines[1])['episode']}: only in {a}"]


def test_bad_requests_and_files_are_one_line_errors(tmp_path):
    with pytest.raises(ConfigError, match="at least 1"):
        write_fingerprints(tmp_path / "x.jsonl", ["oracle-parallel-jaw"], episodes=0)
    bad = tmp_path / "bad.jsonl"
    bad.write_text("not json\n")
    with pytest.raises(ConfigError, match="bad.jsonl:1 is not a fingerprint line"):
        compare_fingerprints(bad, bad)
    with pytest.raises(ConfigError, match="cannot read fingerprints"):
        compare_fingerprints(tmp_path / "missing.jsonl", bad)
    r = subprocess.run([sys.executable, str(SCRIPT), "--compare", str(bad), str(bad)], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr
