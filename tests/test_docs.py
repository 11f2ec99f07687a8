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
