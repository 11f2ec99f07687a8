"""RRT-Connect in MuJoCo: paths are collision-free with the human margin, and timed within limits."""
import numpy as np
import pytest

from handoverkit.control.planning import (
    VELOCITY_LIMIT_RPS,
    CollisionChecker,
    PlannerConfig,
    RRTConnectPlanner,
    time_parameterize,
)
from handoverkit.core.errors import ConfigError
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld


@pytest.fixture(scope="module")
def world():
    w = SimWorld(build_scene(SceneConfig(object="banana", cameras=())), seed=0)
    yield w
    w.close()


def _checker(world, margin=0.05):
    c = CollisionChecker(world.model, world.arm_joints, human_margin_m=margin)
    c.set_scene_state(world.data.qpos)
    return c


def _config_near_hand(world, checker, margin_free: bool):
    """A configuration with the gripper beside the giver's hand: inside or outside the margin."""
    from handoverkit.control.ik import SiteIK
    from handoverkit.core.geometry import Pose

    palm = world.data.xpos[world.model.body("giver/palm").id]
    ik = SiteIK(world.model, world.tcp_site, world.arm_joints)
    q_home = world.data.qpos[world.arm_qpos].copy()
    for dist in (np.linspace(0.35, 0.25, 6) if margin_free else np.linspace(0.26, 0.2, 7)):
        target = Pose(position_m=tuple(palm + np.array([-dist, 0.0, 0.0])), quat_wxyz=(0.5, 0.5, -0.5, 0.5))
        res = ik.solve(target, q_home, world.data.qpos, max_iters=300, position_only=True)
        if res.converged and checker.is_valid(res.q_rad) == margin_free:
            return res.q_rad
    pytest.skip("no such configuration found")


@pytest.mark.sim
def test_the_margin_makes_a_configuration_near_the_hand_invalid(world):
    strict, loose = _checker(world, 0.05), _checker(world, 0.0)
    q = _config_near_hand(world, strict, margin_free=False)
    assert not strict.is_valid(q)
    assert any("giver/" in a or "giver/" in b for a, b in strict.colliding_geoms(q))
    assert loose.is_valid(q)  # without the margin the same configuration is free


@pytest.mark.sim
def test_plans_are_collision_free_and_start_and_end_where_asked(world):
    checker = _checker(world)
    planner = RRTConnectPlanner(checker, PlannerConfig(time_budget_s=1.0))
    q_home = world.data.qpos[world.arm_qpos].copy()
    q_goal = _config_near_hand(world, checker, margin_free=True)
    plan = planner.plan(q_home, q_goal)
    assert plan.solved, plan.reason
    assert np.allclose(plan.path_rad[0], q_home) and np.allclose(plan.path_rad[-1], q_goal)
    traj = time_parameterize(plan.path_rad)
    for t in np.linspace(0, traj.duration_s, 200):
        q, qd = traj.sample(t)
        assert checker.is_valid(q)
        assert np.all(np.abs(qd) <= VELOCITY_LIMIT_RPS * 1.0001)


@pytest.mark.sim
def test_an_invalid_goal_is_reported_not_planned(world):
    checker = _checker(world)
    planner = RRTConnectPlanner(checker)
    q_home = world.data.qpos[world.arm_qpos].copy()
    bad = _config_near_hand(world, checker, margin_free=False)
    plan = planner.plan(q_home, bad)
    assert not plan.solved and "goal configuration is in collision" in plan.reason
    with pytest.raises(ConfigError):
        planner.plan(q_home, np.zeros(3))


def test_time_parameterisation_respects_velocity_and_acceleration_limits():
    path = np.array([[0.0] * 7, [1.0] + [0.0] * 6, [1.0, 0.5] + [0.0] * 5])
    traj = time_parameterize(path, acceleration_limit_rps2=3.0)
    ts = np.linspace(0, traj.duration_s, 4001)
    qd = np.array([traj.sample(t)[1] for t in ts])
    assert np.all(np.abs(qd) <= VELOCITY_LIMIT_RPS + 1e-9)
    acc = np.diff(qd, axis=0) / np.diff(ts)[:, None]
    assert np.abs(acc).max() <= 3.0 * 1.05
    assert np.allclose(traj.sample(traj.duration_s)[0], path[-1])
    with pytest.raises(ConfigError):
        time_parameterize(path[:1])


@pytest.mark.sim
def test_the_checkers_collision_filter_changes_no_answer(world, monkeypatch):
    """The checker makes MuJoCo skip every pair it never reads; over random configurations and
    ones near the giver's hand it answers as a checker that computes every contact."""
    from handoverkit.control import planning

    fast = _checker(world)
    monkeypatch.setattr(planning, "_only_robot_pairs", lambda *a: None)
    full = _checker(world)
    rng = np.random.default_rng(0)
    qs = [rng.uniform(fast.lower, fast.upper) for _ in range(300)]
    home = world.data.qpos[world.arm_qpos].copy()
    qs += [home + rng.normal(scale=0.3, size=home.shape) for _ in range(300)]
    answers = [(fast.is_valid(q), full.is_valid(q)) for q in qs]
    assert all(a == b for a, b in answers)
    assert 0 < sum(a for a, _ in answers) < len(answers)  # both kinds of answer were asked for


@pytest.mark.parametrize("simplify_s", [0.0, 0.05])
@pytest.mark.sim
def test_a_searched_path_is_collision_free_with_either_simplifier(world, monkeypatch, simplify_s):
    checker = _checker(world)
    planner = RRTConnectPlanner(checker, PlannerConfig(time_budget_s=1.0, simplify_s=simplify_s))
    q_home = world.data.qpos[world.arm_qpos].copy()
    q_goal = _config_near_hand(world, checker, margin_free=True)
    edge = planner._edge_valid
    calls = []
    # the straight line is refused once, so that OMPL searches and the simplifier runs
    monkeypatch.setattr(planner, "_edge_valid", lambda a, b: bool(calls.append(1) or len(calls) > 1) and edge(a, b))
    plan = planner.plan(q_home, q_goal)
    assert plan.solved, plan.reason
    assert np.allclose(plan.path_rad[0], q_home) and np.allclose(plan.path_rad[-1], q_goal)
    for a, b in zip(plan.path_rad[:-1], plan.path_rad[1:]):
        assert all(checker.is_valid(a + (b - a) * s) for s in np.linspace(0, 1, 50))


def test_the_simplifier_budget_is_checked():
    with pytest.raises(ConfigError, match="simplify_s"):
        PlannerConfig(simplify_s=-1.0)
