"""Every measured figure the README and the docs quote says when, at which commit and on which
machine it was measured (issue: docs true to the program).

The convention: a line starting `Measured:` directly above or below each table or printed block of
measured figures, e.g.

    Measured: figures written at commit da07e1a (2026-12-24), on the 2-core CPU VM (2 cores, 24 GiB, no GPU).

Each such line names a date, a commit that exists (when the checkout has its history) and a
machine; a markdown table whose header names a measured quantity (success, F1, IoU, ms, force,
...) or whose cells open with counts or figures with units (8/10, 43 %, 27.7 ms) has one within
three lines of it, or is in `NOT_MEASURED` with the reason.
"""
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

PROVENANCE = re.compile(r"^Measured:")
DATE = re.compile(r"\b20\d\d-(0[1-9]|1[0-2])-(0[1-9]|[12]\d|3[01])\b")
COMMIT = re.compile(r"\b[0-9a-f]{7,40}\b")  # an abbreviated or full hash (some are all digits: 2558141)
MACHINE = re.compile(r"\b(VM|machine|GPU|CPU)\b")
# a header cell naming a measured quantity (counts, rates, times, forces, scores)
MEASURED_HEADER = re.compile(
    r"success|\bF1\b|\bFw\b|\bIoU\b|\bms\b| \(s\b| s\)|\bs/|%|\|\s*episodes\b|handed|accuracy|prec\b|prec\.|"
    r"\berr\b|error|\bwall\b|\btime\b|force|median|return|measured|latency|agreement|\bpass\b|\bMAE\b|"
    r"RMSE|\bresult\b|\bfigure\b", re.I)
# or a body cell that opens with a count or a figure with its unit: "8/10", "43 %", "27.7 ms", "141.1 N"
MEASURED_CELL = re.compile(r"\|\s*\**\d+(\.\d+)?\s*(/\s*\d+\b|%|ms\b|s\b|N\b|mm\b|cm\b|deg\b)")
NEAR = 3  # lines between a table and its Measured line, at most

# tables the two patterns take for measured ones whose cells are settings, not measurements:
# (page, the header row as written) -> why
NOT_MEASURED = {
    ("docs/gym.md", "| id | scene | arm, hand | object, offer | default cameras | episode |"):
        "each environment's settings; its episode column is the configured length (15 s, 20 s)",
    ("docs/reliability.md", "| fault | what happens | where |"):
        "what each injected fault does; its figures (30 %, 100-300 ms) are the faults' settings",
}


def _pages():
    return {p.relative_to(ROOT).as_posix(): p.read_text().split("\n") for p in PAGES}


def _tables(lines):
    """(first, last) line index of each markdown table outside code blocks."""
    tables, fence, i = [], False, 0
    while i < len(lines):
        if lines[i].lstrip().startswith("```"):
            fence = not fence
        elif (not fence and lines[i].lstrip().startswith("|") and i + 1 < len(lines)
              and re.match(r"^\s*\|[\s:|-]+\|\s*$", lines[i + 1])):
            j = i
            while j + 1 < len(lines) and lines[j + 1].lstrip().startswith("|"):
                j += 1
            tables.append((i, j))
            i = j
        i += 1
    return tables


def _provenance_lines():
    return [(page, k + 1, line) for page, lines in _pages().items()
            for k, line in enumerate(lines) if PROVENANCE.match(line)]


def test_the_docs_hold_provenance_lines():
    assert len(_provenance_lines()) > 50


@pytest.mark.parametrize("what,pattern", [("a date (YYYY-MM-DD)", DATE), ("a commit (7-40 hex)", COMMIT),
                                          ("a machine", MACHINE)])
def test_every_provenance_line_names(what, pattern):
    lacking = [f"{page}:{n}: {line}" for page, n, line in _provenance_lines() if not pattern.search(line)]
    assert not lacking, f"Measured: lines without {what}:\n" + "\n".join(lacking)


def _history_available() -> bool:
    try:
        shallow = subprocess.run(["git", "rev-parse", "--is-shallow-repository"], cwd=ROOT,
                                 capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return False
    return shallow == "false"


def test_every_commit_a_provenance_line_names_exists():
    if not _history_available():
        pytest.skip("no git history here (not a checkout, or a shallow one)")
    named: dict[str, list[str]] = {}
    for page, n, line in _provenance_lines():
        for c in COMMIT.findall(line):
            named.setdefault(c, []).append(f"{page}:{n}")
    answer = subprocess.run(["git", "cat-file", "--batch-check"], cwd=ROOT, capture_output=True, text=True,
                            input="".join(f"{c}^{{commit}}\n" for c in named), check=True).stdout.splitlines()
    missing = [f"{c} ({', '.join(where)})" for (c, where), out in zip(named.items(), answer) if out.endswith("missing")]
    assert len(answer) == len(named)
    assert not missing, "Measured: lines name commits this history does not hold:\n" + "\n".join(missing)


def _unprovenanced_tables():
    found, allowed = [], set()
    for page, lines in _pages().items():
        for first, last in _tables(lines):
            header = lines[first].strip()
            if not (MEASURED_HEADER.search(header)
                    or any(MEASURED_CELL.search(line) for line in lines[first + 2:last + 1])):
                continue
            if (page, header) in NOT_MEASURED:
                allowed.add((page, header))
                continue
            near = lines[max(0, first - NEAR):first] + lines[last + 1:last + 1 + NEAR]
            if not any(PROVENANCE.match(line) for line in near):
                found.append(f"{page}:{first + 1}: {header[:100]}")
    return found, allowed


def test_every_table_of_measured_figures_has_its_provenance_line():
    found, _ = _unprovenanced_tables()
    assert not found, (f"tables of measured figures without a `Measured:` line within {NEAR} lines (date, "
                       f"commit, machine; or list them in NOT_MEASURED with the reason):\n" + "\n".join(found))


def test_the_allow_list_names_tables_that_exist():
    _, allowed = _unprovenanced_tables()
    assert allowed == set(NOT_MEASURED), f"stale NOT_MEASURED entries: {set(NOT_MEASURED) - allowed}"
