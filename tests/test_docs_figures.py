"""Counts the README and docs quote, checked against the program that they describe (docs drift
otherwise: a fourth effector, a bigger suite)."""
import re
from pathlib import Path

from handoverkit.bench.benchmark import plan_bench
from handoverkit.sim.arms import ARMS
from handoverkit.sim.camera_models import CAMERA_MODELS
from handoverkit.sim.config import HoldType
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.objects import OBJECTS

ROOT = Path(__file__).resolve().parents[1]
WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8}


def _number(text: str) -> int:
    return WORDS[text] if text in WORDS else int(text)


def _flat(path: str) -> str:
    return " ".join((ROOT / path).read_text().split())


def test_the_readmes_world_is_the_registries():
    m = re.search(r"\((\w+) arms, (\w+) end-effectors, a human giver hand with (\w+) holds, a human receiver, "
                  r"(\d+) objects, (\w+) RGB-D camera models", _flat("README.md"))
    assert m, "the README's status line changed its wording: update this test with it"
    arms, effectors, holds, objects, cameras = map(_number, m.groups())
    assert (arms, effectors, holds, objects, cameras) == (len(ARMS), len(EFFECTORS), len(HoldType), len(OBJECTS),
                                                          len(CAMERA_MODELS))


def test_the_quoted_size_of_the_full_suite_is_its_plan():
    episodes = len(plan_bench("v2").jobs)
    quoted = {path: [int(n) for n in re.findall(r"(\d+) episodes", text)]
              for path, text in (("README.md", _flat("README.md").split("--suite v2 --jobs 2 --resume")[1][:80]),
                                 ("docs/benchmark.md", _flat("docs/benchmark.md").split("--suite v2 --jobs 2")[1][:80]))}
    assert quoted == {"README.md": [episodes], "docs/benchmark.md": [episodes]}
