"""The `Measured:` line a report carries (date, commit, machine), as the docs' tables do
(tests/test_docs_provenance.py): a figure copied out of a report keeps where it came from."""
from __future__ import annotations

import datetime
import os
import subprocess
from pathlib import Path

__all__ = ["measured_line"]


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


def measured_line(today: datetime.date | None = None) -> str:
    day = (today or datetime.date.today()).isoformat()
    return f"Measured: {day}, commit {_commit()}, on this machine ({os.cpu_count()} CPU cores, {_memory_gib()})."
