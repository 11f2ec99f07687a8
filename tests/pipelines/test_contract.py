"""Every registered pipeline builds, resets on a matching scene and runs; no pipeline reaches
into the simulator."""
from dataclasses import replace
from pathlib import Path

import pytest

from handoverkit.bench.episode import task_of
from handoverkit.control.handover import Phase
from handoverkit.control.robots.sim import SimRobot
from handoverkit.pipelines import PIPELINES
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

PIPELINE_SRC = Path(__file__).resolve().parents[2] / "src" / "handoverkit" / "pipelines"


def _scene_for(entry):
    """A registered scene with the pipeline's hand and direction (a giver, or a receiver)."""
    for name in SCENES:
        cfg = SCENES.get(name)
        direction_fits = cfg.giver is None if entry.strategy.robot_to_human else cfg.giver is not None
        if EFFECTORS.get(cfg.effector).kind is entry.effector_kind and direction_fits:
            return cfg
    pytest.fail(f"no registered scene has a {entry.effector_kind} hand for {entry.name}")


# The first dexterous scene offers a tennis ball inside the giver's fist, where every grasp of the
# default ahg-sim weights collides with the giver's hand and the three tries end within these
# periods (a measured weakness, docs/dexterous.md); the contract is the chain's, so it runs with
# the weights that plan there.
OVERRIDES = {"dexterous-ahg": ("model=ahg-small",)}


@pytest.mark.parametrize("name", PIPELINES.names())
@pytest.mark.sim
def test_every_pipeline_builds_resets_and_runs_a_few_periods(name):
    entry = PIPELINES.get(name)
    cfg = _scene_for(entry)
    world = SimWorld(build_scene(cfg), seed=0)
    robot = SimRobot(world)
    policy = entry.build(overrides=OVERRIDES.get(name, ()))
    try:
        policy.reset(robot, task_of(cfg))
        for _ in range(60):
            policy.act(robot)
            robot.tick()
        assert isinstance(policy.phase, Phase) and policy.report.events
        assert policy.report.failure is None, policy.report.reason
    finally:
        policy.close()
        robot.close()
        world.close()


def test_no_pipeline_module_mentions_the_simulator():
    offenders = [f"{p.relative_to(PIPELINE_SRC)}:{i + 1}" for p in PIPELINE_SRC.rglob("*.py")
                 for i, line in enumerate(p.read_text().splitlines())
                 if "handoverkit.sim" in line or "world." in line]
    assert not offenders, offenders


@pytest.mark.sim
def test_a_pipeline_refuses_a_robot_with_the_wrong_hand():
    from handoverkit.core.errors import ConfigError

    cfg = replace(SCENES.get("pinch-banana"), cameras=())
    world = SimWorld(build_scene(cfg), seed=0)
    try:
        with pytest.raises(ConfigError, match="needs a soft end-effector"):
            PIPELINES.get("soft-open-palm").build().reset(SimRobot(world), task_of(cfg))
    finally:
        world.close()


def _leaves(config, prefix=""):
    """(dotted name, value) of every field of a config dataclass, nested ones by dots."""
    import dataclasses

    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", value


def _as_text(value) -> str:
    import enum

    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, tuple):
        return ",".join(_as_text(v) for v in value)
    return str(value)


@pytest.mark.parametrize("name", [n for n in PIPELINES.names() if PIPELINES.get(n).config is not None])
def test_every_config_field_is_reachable_by_set(name):
    """`--set FIELD=VALUE` reaches every field of a pipeline's config, the spine's included: each set
    to its own default as text comes back the same."""
    from handoverkit.core.overrides import apply_overrides

    entry = PIPELINES.get(name)
    default = entry.default_config()
    leaves = dict(_leaves(default))
    assert "spine.max_attempts" in leaves and "spine.safety_fraction" in leaves
    unreachable = []
    for field_name, value in leaves.items():
        if isinstance(value, tuple) and not value:
            continue  # an empty tuple has no text form ("" reads as no items only for some types)
        try:
            same = apply_overrides(default, [f"{field_name}={_as_text(value)}"]) == default
        except Exception as exc:  # noqa: BLE001  (reported below, with the field)
            same = False
            value = f"{value!r}: {exc}"
        if not same:
            unreachable.append(f"{field_name} ({value})")
    assert not unreachable, f"{name}: fields --set cannot reach: {', '.join(unreachable)}"
