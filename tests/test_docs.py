"""The Python examples in the docs run as written."""
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.fixture(autouse=True)
def _registries_restored(isolated_registries):
    """The examples register objects and pipelines: nothing they add outlives the test."""


@pytest.mark.parametrize("page", ["python.md", "extending.md"])
@pytest.mark.sim
@pytest.mark.episode
def test_every_python_block_of_the_page_runs(page, tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(), flags=re.S)
    assert blocks, f"{page} has no python blocks"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"{page} block {k}", "exec"), namespace)  # noqa: S102 - our own docs


def test_every_path_in_the_architectures_where_table_exists():
    root = DOCS.parent
    page = (DOCS / "architecture.md").read_text()
    section = page[page.index("## Where does X live"):].split("\n## ")[0]
    rows = [line for line in section.splitlines() if line.startswith("| ")]
    paths = [p for row in rows for p in re.findall(r"`([\w./]+(?:\.py|/))`", row)]
    assert len(paths) > 40
    missing = [p for p in paths
               if not (root / p if p.split("/")[0] in ("tests", "scripts", "docs") else root / "src" / "handoverkit" / p).exists()]
    assert not missing, f"docs/architecture.md names paths that do not exist: {missing}"


def test_the_architectures_phases_are_the_spines():
    from handoverkit.control.handover import Phase

    page = (DOCS / "architecture.md").read_text()
    diagram = page[page.index("stateDiagram-v2"):].split("```")[0]
    table = page[page.index("| phase | what the spine does in it |"):].split("\n\n")[0]
    in_table = re.findall(r"^\| `([A-Z_]+)` \|", table, flags=re.M)
    assert sorted(in_table) == sorted(p.name for p in Phase)
    # BACK_OFF (from any phase, on too much force) and ENDED are in the table only
    assert set(re.findall(r"\b([A-Z][A-Z_]+)\b", diagram)) == {p.name for p in Phase} - {"BACK_OFF", "ENDED"}


def test_the_architectures_diagram_is_the_transition_table():
    from handoverkit.control.handover.phases import TRANSITIONS, Phase

    page = (DOCS / "architecture.md").read_text()
    diagram = page[page.index("stateDiagram-v2"):].split("```")[0]
    drawn = {(Phase[a], Phase[b]) for a, b in re.findall(r"^\s*([A-Z_]+) --> ([A-Z_]+)", diagram, flags=re.M)}
    held = {(a, b) for a, targets in TRANSITIONS.items() for b in targets}
    assert drawn == held, f"drawn, not in the table: {drawn - held}; in the table, not drawn: {held - drawn}"
