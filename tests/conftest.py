"""Loaded before any test module: handoverkit sets MUJOCO_GL (headless EGL) before MuJoCo is
first imported, whichever test module pytest collects first."""
import functools
import sys

import pytest

import handoverkit  # noqa: F401

# Where the environment sets PYTHONDONTWRITEBYTECODE (this VM does), every run would compile the
# package and rewrite the assertions of 200 test modules afresh, and so would every command a test
# starts: 13 s of collection per worker instead of 6. The caches go in the git-ignored __pycache__
# folders; commands the tests start read them.
sys.dont_write_bytecode = False


@pytest.fixture
def isolated_registries(monkeypatch):
    """Copies of the global registries (objects, scenes, pipelines, policies) and of the loaded
    plugins, so that what a test registers does not outlive it."""
    import handoverkit.plugins as plugins
    from handoverkit.bench.policies import POLICIES
    from handoverkit.pipelines import PIPELINES
    from handoverkit.sim.objects import OBJECTS
    from handoverkit.sim.scenes import SCENES

    for registry in (OBJECTS, SCENES, PIPELINES, POLICIES):
        monkeypatch.setattr(registry, "_entries", dict(registry._entries))
    monkeypatch.setattr(plugins, "_LOADED", dict(plugins._LOADED))


# ---- the markers (pyproject.toml): `sim` builds a MuJoCo world, `episode` runs an episode -------------------------
# Every MuJoCo model compile and every episode world is counted; a test that causes one in its set-up or its body
# without the marker fails, saying so. Work in other processes (a command run as a subprocess, batch workers) is not
# seen: such tests carry their marker by hand. A world built by a shared fixture is counted for the first test that
# asks for it; `pytest -m "not sim and not episode"` builds every fixture itself, so it finds a test that uses one
# unmarked.
_USES = {"sim": 0, "episode": 0}


def _counting(fn, what):
    @functools.wraps(fn)
    def counted(*args, **kwargs):
        _USES[what] += 1
        return fn(*args, **kwargs)

    return counted


def pytest_configure(config):
    import mujoco

    import handoverkit.bench.episode as episode

    for name in ("from_xml_string", "from_xml_path", "from_binary_path"):
        setattr(mujoco.MjModel, name, staticmethod(_counting(getattr(mujoco.MjModel, name), "sim")))
    mujoco.MjSpec.compile = _counting(mujoco.MjSpec.compile, "sim")
    episode.run_episode = _counting(episode.run_episode, "episode")  # before any module imports it by name


def _check_marks(item, before):
    missing = [m for m in ("sim", "episode") if _USES[m] > before[m] and item.get_closest_marker(m) is None]
    if missing:
        what = {"sim": "builds a MuJoCo model", "episode": "runs an episode"}
        pytest.fail(f"{item.nodeid} {' and '.join(what[m] for m in missing)}: mark it "
                    + " and ".join(f"@pytest.mark.{m}" for m in missing), pytrace=False)


def _marks_checked(item):
    before = dict(_USES)
    result = yield
    _check_marks(item, before)
    return result


pytest_runtest_setup = pytest.hookimpl(wrapper=True)(_marks_checked)  # fixtures
pytest_runtest_call = pytest.hookimpl(wrapper=True)(_marks_checked)  # the test itself


def pytest_collection_modifyitems(config, items):
    """The real Flower and Ray runs (`slow`, a minute or so each) first, in collection order
    otherwise: with two workers (`-n 2`), one of them runs the long ones while the other works
    through the rest, instead of one running them alone at the end."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
