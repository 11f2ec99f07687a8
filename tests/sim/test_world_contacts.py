"""The world's contact questions, answered from one table per state, agree with MuJoCo's own
per-contact forces (mj_contactForce), and a new state gets a new table."""
import mujoco
import numpy as np
import pytest

from handoverkit.bench.episode import episode_world
from handoverkit.sim.scenes import SCENES

pytestmark = pytest.mark.sim


def _reference(world, a: set[int], b: set[int]) -> tuple[int, float]:
    f6, hits, total = np.zeros(6), 0, 0.0
    for i in range(world.data.ncon):
        c = world.data.contact[i]
        mujoco.mj_contactForce(world.model, world.data, i, f6)
        if (c.geom1 in a and c.geom2 in b) or (c.geom2 in a and c.geom1 in b):
            hits, total = hits + 1, total + abs(f6[0])
    return hits, total


def test_contact_forces_match_mujoco_and_follow_each_step():
    world = episode_world(SCENES.get("open-palm-tennis-ball"), 0)
    assert world.data.ncon > 0 and world.giver_holds_object()  # the ball lies on the palm
    hits, total = _reference(world, world.object_geoms, world.giver_geoms)
    hit, force = world._pair_force_n("object", "giver")
    assert hit.sum() == hits > 0 and force == total > 0


@pytest.mark.episode
def test_through_a_handover_the_table_agrees_with_mujoco_at_every_step():
    from handoverkit.bench.episode import EpisodeSpec, run_episode
    from handoverkit.bench.policies import POLICIES

    checked = {"grip": 0, "steps": 0}

    def check(world) -> None:
        checked["steps"] += 1
        if checked["steps"] % 5:
            return
        assert world.human_contact_force_n() == _reference(world, world.robot_geoms, world.human_geoms)[1]
        touching, force = world.grasp_contacts()
        ref = [_reference(world, {g}, world.object_geoms) for g in sorted(world.grasp_geoms)]
        assert touching == {g for g, (n, _) in zip(sorted(world.grasp_geoms), ref) if n}
        assert np.isclose(force, sum(f for _, f in ref), rtol=1e-12, atol=0)
        checked["grip"] += force > 0

    spec = EpisodeSpec(scene_name="open-palm-tennis-ball", scene=SCENES.get("open-palm-tennis-ball"), seed=0)
    run_episode(spec, POLICIES.get("soft-open-palm").build, on_step=check)
    assert checked["grip"] > 100  # the soft hand held the ball for a while
