"""What importing the modules that run beside real hardware really loads: no simulator module
(and, for the robot drivers, not MuJoCo). tests/test_layers.py reads the imports from the source;
this imports them, so an import hidden behind a name lookup or a plugin is caught too.

All of them are imported in one fresh interpreter, one after another, each checked as it comes:
a module that brings the simulator in is named, and every module after it is checked against what
it adds. (One interpreter instead of one per module: each start imports torch, 2-4 s here.)
"""
from __future__ import annotations

import json
import subprocess
import sys

# (module, what it must not load): the strict ones first, so that a later module's MuJoCo is not
# blamed on them
FORBIDDEN = {
    "sim": ("handoverkit.sim",),
    "sim+mujoco": ("handoverkit.sim", "mujoco"),
}
MODULES = (
    ("handoverkit.control.robots.fake", "sim+mujoco"),  # the fake robot of the fast tests
    ("handoverkit.control.robots.franka", "sim+mujoco"),  # the real driver: its kinematics are its own
    ("handoverkit.pipelines", "sim"),  # every pipeline: perception and grasps from sensors only
    ("handoverkit.perception.affordance_icp", "sim"),
    ("handoverkit.perception.affordance_models", "sim"),
    ("handoverkit.grasping.orientation", "sim"),
    ("handoverkit.grasping.orientation_data", "sim"),
    ("handoverkit.learning.ahg.predict", "sim"),
    ("handoverkit.learning.ahg.train", "sim"),
    ("handoverkit.learning.hanet.predict", "sim"),
)
PROBE = """
import importlib, json, sys
modules, forbidden = json.loads(sys.argv[1]), json.loads(sys.argv[2])
found = {}
for name, rule in modules:
    before = set(sys.modules)
    importlib.import_module(name)
    bad = sorted(m for m in sys.modules if any(m == p or m.startswith(p + ".") for p in forbidden[rule]))
    if bad:
        found[name] = {"loaded": bad, "new": sorted(set(bad) - before)}
print(json.dumps(found))
"""


def test_no_hardware_side_module_loads_the_simulator():
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps(MODULES), json.dumps(FORBIDDEN)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    found = json.loads(r.stdout.strip().splitlines()[-1])
    assert found == {}, found


def test_the_probe_names_the_module_that_loads_a_forbidden_one():
    """The check itself can fail: the module that brings a forbidden one in is named, with it (a
    standard-library package stands in for the simulator, so the probe starts in a blink)."""
    modules = (("handoverkit.core.errors", "email"), ("email.mime.text", "email"))
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps(modules), json.dumps({"email": ["email"]})],
                       capture_output=True, text=True, timeout=120)
    found = json.loads(r.stdout.strip().splitlines()[-1])
    assert list(found) == ["email.mime.text"] and "email.mime.text" in found["email.mime.text"]["new"]
