"""Loaded before any test module: handoverkit sets MUJOCO_GL (headless EGL) before MuJoCo is
first imported, whichever test module pytest collects first."""
import pytest

import handoverkit  # noqa: F401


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
