"""User plugins by file, by module name and by entry point: what they register is usable, failures are one line."""
from __future__ import annotations

import sys
import textwrap

import pytest

from handoverkit import plugins
from handoverkit.core.errors import ConfigError
from handoverkit.plugins import load_entry_point_plugins, load_plugins, loaded_plugins
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.scenes import SCENES, compose

MUG_PLUGIN = '''
"""Registers a mesh object from the OBJ file beside this plugin."""
from pathlib import Path

from handoverkit.sim.mesh_objects import mesh_object
from handoverkit.sim.objects import OBJECTS, Affordance

HERE = Path(__file__).parent
(HERE / "block.obj").write_text(
    "v 0 0 0\\nv 4 0 0\\nv 0 6 0\\nv 4 6 0\\nv 0 0 9\\nv 4 0 9\\nv 0 6 9\\nv 4 6 9\\n"
    "f 1 3 4\\nf 1 4 2\\nf 5 6 8\\nf 5 8 7\\nf 1 2 6\\nf 1 6 5\\nf 3 7 8\\nf 3 8 4\\nf 1 5 7\\nf 1 7 3\\nf 2 4 8\\nf 2 8 6\\n")
OBJECTS.add("plugin-block", mesh_object(HERE / "block.obj", name="plugin-block", size_m=0.09, mass_kg=0.08,
                                        affordance=Affordance.WRAP_GRASP, decomposition="hull"))
'''


@pytest.fixture(autouse=True)
def _isolated(monkeypatch, tmp_path):
    """Registries, the loaded-plugin record and sys.modules are as before once the test ends."""
    monkeypatch.setattr(OBJECTS, "_entries", dict(OBJECTS._entries))
    monkeypatch.setattr(SCENES, "_entries", dict(SCENES._entries))
    monkeypatch.setattr(plugins, "_LOADED", {})
    monkeypatch.setenv("HANDOVERKIT_CACHE_DIR", str(tmp_path / "cache"))
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        if name.startswith(("handoverkit_plugin_", "hk_test_")):
            del sys.modules[name]


def _write(path, text):
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.sim
def test_plugin_file_registers_a_mesh_object_that_scenes_use(tmp_path):
    plugin = _write(tmp_path / "my_objects.py", MUG_PLUGIN)
    (module,) = load_plugins([str(plugin)])
    assert "plugin-block" in OBJECTS
    config = compose("pinch-banana", object="plugin-block")
    assert config.object == "plugin-block"
    from handoverkit.sim.scene import build_scene

    built = build_scene(config)
    assert built.obj.size_m == pytest.approx((0.04, 0.06, 0.09))
    assert module.__file__ == str(plugin)
    assert loaded_plugins() == (str(plugin.resolve()),)


def test_loading_the_same_plugin_twice_imports_it_once(tmp_path):
    plugin = _write(tmp_path / "my_objects.py", MUG_PLUGIN)
    first = load_plugins([str(plugin)])
    assert load_plugins([str(plugin), str(plugin)]) == first * 2  # no "registered twice"


def test_dotted_module_and_function_forms(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    _write(tmp_path / "hk_test_scenes.py", """
        from handoverkit.sim.config import SceneConfig
        from handoverkit.sim.scenes import SCENES

        SCENES.add("plugin-scene", SceneConfig(object="orange"))

        def register():
            SCENES.add("plugin-scene-2", SceneConfig(object="lime"))
    """)
    load_plugins(["hk_test_scenes", "hk_test_scenes:register"])
    assert compose("plugin-scene").object == "orange"
    assert compose("plugin-scene-2").object == "lime"
    _write(tmp_path / "file_plugin.py", "CALLS = []\ndef setup():\n    CALLS.append(1)\n")
    (module,) = load_plugins([f"{tmp_path / 'file_plugin.py'}:setup"])
    assert module.CALLS == [1]


@pytest.mark.parametrize("spec, body, match", [
    ("hk_test_no_such_module", None, r"plugin 'hk_test_no_such_module': no module named 'hk_test_no_such_module'"),
    ("missing_file.py", None, r"plugin 'missing_file.py': no such file .*missing_file.py"),
    ("hk_test_boom.py", "raise RuntimeError('boom')\n", r"plugin '.*hk_test_boom.py' failed to import: RuntimeError: boom"),
    ("hk_test_dep.py", "import hk_test_not_installed\n",
     r"failed to import: ModuleNotFoundError: No module named 'hk_test_not_installed'"),
    ("hk_test_syntax.py", "def broken(:\n", r"failed to import: SyntaxError"),
    ("hk_test_mesh.py", "from handoverkit.sim.mesh_objects import mesh_object\nmesh_object('nope.stl')\n",
     r"failed to import: ConfigError: mesh file 'nope.stl' not found"),
    ("hk_test_func.py:nothing", "x = 1\n", r"has no function 'nothing'"),
])
def test_failures_are_one_config_error_naming_the_plugin(tmp_path, monkeypatch, spec, body, match):
    monkeypatch.chdir(tmp_path)
    if body is not None:
        (tmp_path / spec.split(":")[0]).write_text(body)
    with pytest.raises(ConfigError, match=match) as info:
        load_plugins([spec])
    assert "\n" not in str(info.value)
    assert not loaded_plugins()


def test_entry_point_plugins_are_loaded(tmp_path, monkeypatch):
    # An installed distribution as importlib.metadata finds it: a dist-info folder on the path.
    dist = tmp_path / "hk_test_dist-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: hk-test-dist\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[handoverkit.plugins]\nextra-scenes = hk_test_ep_scenes\n")
    _write(tmp_path / "hk_test_ep_scenes.py", """
        from handoverkit.sim.config import SceneConfig
        from handoverkit.sim.scenes import SCENES

        SCENES.add("entry-point-scene", SceneConfig(object="golf-ball"))
    """)
    monkeypatch.syspath_prepend(str(tmp_path))
    modules = load_entry_point_plugins()
    assert [m.__name__ for m in modules if m.__name__.startswith("hk_test")] == ["hk_test_ep_scenes"]
    assert compose("entry-point-scene").object == "golf-ball"
    assert "hk_test_ep_scenes" in loaded_plugins()


def test_a_failing_entry_point_names_its_distribution(tmp_path, monkeypatch):
    dist = tmp_path / "hk_test_bad-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: hk-test-bad\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[handoverkit.plugins]\nbad = hk_test_absent_module\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ConfigError, match=r"entry point 'bad' of hk-test-bad \(handoverkit.plugins\): plugin "
                                          r"'hk_test_absent_module': no module named"):
        load_entry_point_plugins()


def test_a_plugin_pipeline_is_a_policy_even_when_the_policies_were_listed_before(tmp_path, monkeypatch):
    from handoverkit.bench.policies import POLICIES
    from handoverkit.pipelines import PIPELINES

    monkeypatch.setattr(PIPELINES, "_entries", dict(PIPELINES._entries))
    monkeypatch.setattr(POLICIES, "_entries", dict(POLICIES._entries))
    plugin = _write(tmp_path / "my_pipeline.py", """
        from handoverkit.control.handover import HandoverStrategy
        from handoverkit.pipelines.registry import register_pipeline


        class HkTestPipeline(HandoverStrategy):
            name = "hk-test-pipeline"


        register_pipeline(HkTestPipeline, None, "a test pipeline")
    """)
    load_plugins([str(plugin)])
    assert POLICIES.get("hk-test-pipeline") is PIPELINES.get("hk-test-pipeline")
