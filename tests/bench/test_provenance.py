"""A report's `Measured:` line: the date, the checkout's commit and the machine, in the form the
docs' provenance test accepts, so a table copied out of a report passes it."""
import datetime
import re
import subprocess
from pathlib import Path

import pytest

from handoverkit.bench.provenance import measured_line

ROOT = Path(__file__).resolve().parents[2]


def test_the_line_has_the_date_the_commit_and_the_machine():
    line = measured_line(datetime.date(2026, 12, 25))
    assert line.startswith("Measured: 2026-12-25, commit ")
    assert re.search(r"\b(VM|machine|GPU|CPU)\b", line) and re.search(r"\d+ CPU cores, \d+ GiB", line)


def test_in_a_git_checkout_the_commit_is_head():
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    assert f"commit {head}" in measured_line()


def test_without_git_the_commit_is_said_to_be_unknown(monkeypatch):
    import handoverkit.bench.provenance as provenance

    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(provenance.subprocess, "run", no_git)
    assert "commit unknown (no git checkout)" in measured_line()


def test_an_experiment_report_carries_it(tmp_path):
    from handoverkit.bench.experiments.runner import write_report

    report = write_report("soft-1", tmp_path / "none.jsonl", tmp_path)
    assert any(line.startswith("Measured: ") for line in report.read_text().splitlines())


def test_the_report_names_the_commits_its_runs_started_from_not_the_one_it_is_written_at(tmp_path, monkeypatch):
    import handoverkit.bench.provenance as provenance
    from handoverkit.bench.experiments.runner import write_report

    for commit in ("aaa1111", "aaa1111", "bbb2222"):  # a run, a resumed run of the same code, one of newer code
        monkeypatch.setattr(provenance, "_commit", lambda c=commit: c)
        provenance.note_run_start(tmp_path)
    monkeypatch.setattr(provenance, "_commit", lambda: "ccc3333")  # the checkout when the report is written
    line = next(ln for ln in write_report("soft-1", tmp_path / "none.jsonl", tmp_path).read_text().splitlines()
                if ln.startswith("Measured: "))
    assert "commits aaa1111, bbb2222 (a resumed run)" in line and "ccc3333" not in line
    (tmp_path / provenance.RUNS_FILE).write_text("aaa1111\n")
    assert ", commit aaa1111, on this machine" in provenance.measured_line(out=tmp_path)
