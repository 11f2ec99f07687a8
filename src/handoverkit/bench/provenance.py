"""The `Measured:` line a report carries (date, commit, machine), as the docs' tables do
(tests/test_docs_provenance.py): a figure copied out of a report keeps where it came from."""
from __future__ import annotations

import datetime
import os
import subprocess
from pathlib import Path

__all__ = ["measured_line", "note_run_start"]

RUNS_FILE = "commits.txt"  # in an experiment's output folder: the commit of every run that added episodes


def _commit() -> str:
    """The checkout's short commit ("+ uncommitted changes" when tracked files differ from it), or
    "unknown (no git checkout)"."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True,
                              timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here, capture_output=True,
                               text=True, timeout=5, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown (no git checkout)"
    return f"{head} + uncommitted changes" if dirty else head


def _memory_gib() -> str:
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return "? GiB"
    return f"{pages * size / 2 ** 30:.0f} GiB"


def note_run_start(out: Path) -> None:
    """Record, before its episodes run, the commit a run of an experiment runs: a report written
    later (the code may have moved on meanwhile) names the code that made its episodes."""
    out.mkdir(parents=True, exist_ok=True)
    with (out / RUNS_FILE).open("a") as f:
        f.write(_commit() + "\n")


def measured_line(today: datetime.date | None = None, out: Path | None = None) -> str:
    """The line for a report of the episodes in `out` (the commits its runs noted, in order, each
    once), or of the checkout now when no run noted one."""
    day = (today or datetime.date.today()).isoformat()
    noted = (out / RUNS_FILE).read_text().split("\n") if out is not None and (out / RUNS_FILE).is_file() else []
    commits = list(dict.fromkeys(c.strip() for c in noted if c.strip()))
    which = f"commit {commits[0]}" if len(commits) == 1 else \
        f"commits {', '.join(commits)} (a resumed run)" if commits else f"commit {_commit()}"
    return f"Measured: {day}, {which}, on this machine ({os.cpu_count()} CPU cores, {_memory_gib()})."
