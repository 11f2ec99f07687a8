"""The dexterous-ahg pipeline (seed 002): its registration and configuration, its perception helpers,
and one episode end to end on the rendered two-camera scene."""
import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.core.effector import EffectorKind
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.dexterous import DexterousAhgConfig
from handoverkit.sim.scenes import SCENES


def test_registered_for_the_dexterous_hand():
    entry = PIPELINES.get("dexterous-ahg")
    assert entry.effector_kind is EffectorKind.DEXTEROUS
    assert entry.default_config().model == "ahg-sim"


@pytest.mark.parametrize("override", ["model=no-such-weights", "giver_side=behind", "approach_filter_deg=200",
                                      "pregrasp_m=0", "max_planning_failures=0", "segmenter=yolo"])
def test_bad_configuration_is_a_config_error(override):
    with pytest.raises(ConfigError):
        PIPELINES.get("dexterous-ahg").build(overrides=(override,))


def test_the_same_camera_twice_is_refused():
    with pytest.raises(ConfigError, match="two different cameras"):
        DexterousAhgConfig(low_camera="dex-low", high_camera="dex-low")


@pytest.mark.episode
@pytest.mark.sim
def test_one_episode_perceives_plans_approaches_and_closes_on_the_ball():
    """Rendered frames of both cameras, AHG-Net, RRT-Connect, the taxonomy's closure on the ball,
    the hold sensed, the release, the carry to the goal: the whole handover."""
    scene = "dexterous-ur5e-tennis-ball"
    spine = {}

    def make():
        # ahg-small: on a ball inside the giver's fist the synthetic-label net took seeds 0-5 of this
        # scene, the default ahg-sim one of them (docs/dexterous.md); this test is the chain, not the net
        spine["policy"] = PIPELINES.get("dexterous-ahg").build(overrides=("model=ahg-small",))
        return spine["policy"]

    out = run_episode(EpisodeSpec(scene_name=scene, scene=SCENES.get(scene), seed=2, max_sim_s=25.0), make)
    phases = [name for _, name in out.events]
    assert out.status is EpisodeStatus.SUCCESS, out.reason
    assert {"approach", "close"} <= set(phases), phases
    closed = next(e for e in phases if e.startswith("closed:"))
    assert int(closed.split()[1]) >= 2, closed  # at least thumb and one finger stopped on the ball
    strategy = spine["policy"].strategy
    plan = strategy.trace[-1]
    assert plan["plan"]["after_filter"] < plan["plan"]["predicted"]  # the approach filter removed some
    approach = np.array(plan["approach"])
    assert np.degrees(np.arccos(approach @ np.array(plan["toward_robot"]))) >= 85.0
    assert set(strategy.timings_s) == {"input", "points", "filter", "net"}
    assert all(v > 0 for v in strategy.timings_s.values())
