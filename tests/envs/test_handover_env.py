"""The Gymnasium environments: Gymnasium's own checker on every registered one, the safety stop,
the judge's statuses as rewards and terminations, and the actions moving the robot as documented."""
from __future__ import annotations

from dataclasses import replace

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import handoverkit.envs
from handoverkit.core.errors import ConfigError, EpisodeEndedError, UnknownNameError
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.envs import ENV_TASKS, HandoverEnv

PARALLEL = "handoverkit/ParallelJawHandover-v0"
SMALL = {"image_width_px": 64}


@pytest.mark.sim
@pytest.mark.parametrize("env_id, options", [(name, {}) for name in ENV_TASKS.names()]
                         + [(PARALLEL, {"action_mode": "joints", "cameras": ("side",), "depth": False})])
def test_gymnasiums_checker_passes_for_every_environment(env_id, options, recwarn):
    env = gymnasium.make(env_id, **SMALL, **options)
    check_env(env.unwrapped)  # spaces, seeded resets, a deterministic step, rgb_array rendering, close twice
    assert not [str(w.message) for w in recwarn if "WARN:" in str(w.message)]  # gymnasium.logger.warn
    obs, _ = env.reset(seed=3)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space and np.isfinite(reward)
        assert set(info) >= {"status", "reason", "is_success", "sim_time_s", "human_force_n"}
    env.close()


def test_every_task_is_registered_on_import():
    assert {f"handoverkit/{n}-v0" for n in ("ParallelJawHandover", "SoftHandover", "DexterousHandover", "RobotToHuman")} \
        <= set(gymnasium.registry)
    handoverkit.envs.register_envs()  # again: nothing changes, nothing is registered twice
    assert gymnasium.spec(PARALLEL).entry_point == "handoverkit.envs.env:HandoverEnv"


@pytest.mark.sim
def test_a_reset_option_gives_the_benchmarks_episode():
    """Also made by the module-prefixed id, which imports handoverkit.envs first."""
    from handoverkit.bench.episode import episode_world

    env = gymnasium.make(f"handoverkit.envs:{PARALLEL}", cameras=())
    env.reset(options={"episode_seed": 4})
    world = env.unwrapped._world
    bench = episode_world(env.unwrapped.scene_config, 4)
    assert np.allclose(world.data.xpos[world.object_body], bench.data.xpos[bench.object_body])
    env.close()
    bench.close()


@pytest.mark.sim
def test_the_observed_cameras_render_at_the_configured_width_with_depth():
    env = HandoverEnv(PARALLEL, cameras=("front",), image_width_px=80, depth=True)
    obs, _ = env.reset(seed=0)
    assert obs["front_rgb"].shape == (60, 80, 3) and obs["front_rgb"].dtype == np.uint8
    assert obs["front_depth"].shape == (60, 80) and (obs["front_depth"] > 0).mean() > 0.5
    assert "wrist_rgb" not in obs and "hand_joints_rad" not in obs  # a parallel jaw has no finger joints
    env.close()


@pytest.mark.sim
def test_a_twist_moves_the_tool_along_it_and_the_closure_closes_the_jaw():
    env = HandoverEnv(PARALLEL, cameras=())
    obs, _ = env.reset(seed=0)
    start = obs["tool_position_m"].copy()
    up = np.array([0, 0, 1.0, 0, 0, 0, 1.0], np.float32)  # 0.25 m/s up, jaw closed
    for _ in range(8):  # 0.4 s
        obs, *_ = env.step(up)
    moved = obs["tool_position_m"] - start
    assert 0.07 < moved[2] < 0.11 and np.abs(moved[:2]).max() < 0.01
    assert obs["effector"][0] == 1.0 and obs["effector"][1] > 0.4  # commanded, and measured on the way to it
    env.close()


@pytest.mark.sim
def test_joint_actions_are_targets_around_home():
    env = HandoverEnv(PARALLEL, cameras=(), action_mode="joints", max_joint_speed_radps=2.0)
    obs, _ = env.reset(seed=0)
    home = obs["joint_positions_rad"].copy()
    assert env.action_space.shape == (8,)
    action = np.zeros(8, np.float32)
    action[0] = 0.3  # home + 0.3 rad on the first joint
    for _ in range(10):
        obs, *_ = env.step(action)
    assert abs(obs["joint_positions_rad"][0] - home[0] - 0.3) < 0.03
    assert np.abs(obs["joint_positions_rad"][1:] - home[1:]).max() < 0.03
    env.close()


@pytest.fixture
def low_limit_scene(isolated_registries):
    from handoverkit.sim.scenes import SCENES

    SCENES.add("pinch-banana-2n", replace(SCENES.get("pinch-banana"), contact_force_limit_n=2.0))
    return "pinch-banana-2n"


@pytest.mark.sim
def test_force_on_the_person_stops_the_arm_in_that_physics_step_and_ends_the_episode(low_limit_scene, monkeypatch):
    """Driven into the giver's palm (a 2 N limit, so that it comes soon): the physics step whose force
    exceeds the limit is the last one, the arm is stopped in it, and stepping on is refused."""
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.sim.world import SimWorld

    steps: list[tuple[float, float]] = []
    stops: list[float] = []
    world_step, robot_stop = SimWorld.step, SimRobot.stop
    monkeypatch.setattr(SimWorld, "step", lambda w: (world_step(w), steps.append((w.time_s, w.human_contact_force_n()))))
    monkeypatch.setattr(SimRobot, "stop", lambda r: (stops.append(r.time_s), robot_stop(r)))
    env = HandoverEnv(PARALLEL, scene=low_limit_scene, cameras=())
    obs, _ = env.reset(seed=0)
    world = env._world
    palm = np.asarray(world.ground_truth().palm_pose.position_m)
    for _ in range(100):
        action = np.zeros(7, np.float32)
        action[:3] = np.clip(5 * (palm - obs["tool_position_m"]), -1, 1)
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert terminated and not truncated and info["status"] == "human_contact"
    assert reward <= env.config.reward.human_contact + 0.1
    over = [t for t, f in steps if f > 2.0]
    assert over == [steps[-1][0]] and stops == [steps[-1][0]]  # the first step over the limit was the last
    taken = len(steps)
    with pytest.raises(EpisodeEndedError, match="human_contact.*call reset"):
        env.step(np.full(7, 1.0, np.float32))
    assert len(steps) == taken  # the refused call moved nothing
    env.close()


@pytest.mark.sim
def test_the_judges_statuses_end_the_episode_with_their_rewards(monkeypatch):
    env = HandoverEnv(PARALLEL, cameras=(), reward={"shaping": 0.0, "success": 7.0})
    env.reset(seed=0)
    monkeypatch.setattr(env._judge, "step", lambda report: (EpisodeStatus.SUCCESS, "held in the goal region"))
    _, reward, terminated, truncated, info = env.step(np.zeros(7, np.float32))
    assert (reward, terminated, truncated, info["is_success"]) == (7.0, True, False, True)
    env.reset(seed=0)
    monkeypatch.setattr(env._judge, "step", lambda report: (EpisodeStatus.OBJECT_DROP, "the object fell"))
    _, reward, terminated, truncated, info = env.step(np.zeros(7, np.float32))
    assert (reward, terminated, truncated, info["status"]) == (-2.0, True, False, "object_drop")
    env.close()


@pytest.mark.sim
def test_the_time_limit_truncates():
    env = HandoverEnv(PARALLEL, cameras=(), control_period_s=0.1, max_episode_s=0.3)
    env.reset(seed=0)
    results = [env.step(np.zeros(7, np.float32)) for _ in range(3)]
    assert [(r[2], r[3]) for r in results] == [(False, False), (False, False), (False, True)]
    assert results[-1][4]["status"] == "timeout"
    env.close()


@pytest.mark.sim
def test_diverged_physics_truncates_as_the_benchmark_counts_it(monkeypatch):
    from handoverkit.control.robots.sim import SimRobot
    from handoverkit.core.errors import SimulationError

    env = HandoverEnv(PARALLEL, cameras=())
    first, _ = env.reset(seed=0)

    def diverge(robot):
        raise SimulationError("physics diverged at t=0.002 s (NaN or exploding velocity)")

    monkeypatch.setattr(SimRobot, "tick", diverge)
    obs, reward, terminated, truncated, info = env.step(np.zeros(7, np.float32))
    assert (terminated, truncated, info["status"], reward) == (False, True, "timeout", 0.0)
    assert info["reason"].startswith("simulation diverged") and obs is first  # the last observation stands
    env.close()


@pytest.mark.sim
def test_bad_actions_and_options_name_what_is_accepted():
    env = HandoverEnv(PARALLEL, cameras=())
    with pytest.raises(EpisodeEndedError, match="not been reset"):
        env.step(np.zeros(7, np.float32))
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=r"twist action is 7 finite numbers \(linear x, y, z"):
        env.step(np.zeros(6, np.float32))
    with pytest.raises(ConfigError, match="NaN or inf"):
        env.step(np.full(7, np.nan, np.float32))
    with pytest.raises(ConfigError, match="accepted: episode_seed"):
        env.reset(options={"seed": 1})
    env.close()


def test_bad_configuration_is_refused_before_a_world_is_built():
    with pytest.raises(ConfigError, match="unknown environment option.*accepted: action_mode"):
        HandoverEnv(PARALLEL, camera=("front",))
    with pytest.raises(ConfigError, match="action_mode must be one of twist, joints"):
        HandoverEnv(PARALLEL, action_mode="torque")
    with pytest.raises(ConfigError, match="unknown reward option.*accepted: human_contact"):
        HandoverEnv(PARALLEL, reward={"contact": -1.0})
    with pytest.raises(ConfigError, match="human_contact must be negative"):
        HandoverEnv(PARALLEL, reward={"human_contact": 5.0})
    with pytest.raises(ConfigError, match="render_mode must be one of rgb_array"):
        HandoverEnv(PARALLEL, render_mode="human")
    with pytest.raises(UnknownNameError, match="unknown environment 'handoverkit/Nope-v0'"):
        HandoverEnv("handoverkit/Nope-v0")
    with pytest.raises(UnknownNameError, match="unknown camera of scene 'pinch-banana' 'palm-kinect'; accepted: front"):
        HandoverEnv(PARALLEL, cameras=("palm-kinect",))
    with pytest.raises(UnknownNameError, match="unknown scene 'nowhere'"):
        HandoverEnv(PARALLEL, scene="nowhere")


@pytest.mark.sim
def test_an_agent_that_knows_where_the_object_is_succeeds_through_the_actions():
    """Through the twist and closure actions alone, steered by the simulator's truth (which an agent
    never gets): straight to the object, close, wait for the giver to let go, carry it to the goal."""
    env = HandoverEnv(PARALLEL, cameras=())
    obs, _ = env.reset(options={"episode_seed": 0})
    world = env._world
    goal = np.asarray(world.scene.config.goal_position_m)
    closed_at, total = None, 0.0
    for k in range(200):
        obj = world.data.xpos[world.object_body].copy()
        action = np.zeros(7, np.float32)
        if closed_at is None:
            error = obj - obs["tool_position_m"]
            action[:3] = np.clip(6 * error, -1, 1)
            closed_at = k if np.linalg.norm(error) < 0.008 else None
        else:
            action[6] = 1.0
            if k - closed_at > 10 and world.giver_state.value == "released":
                action[:3] = np.clip(4 * (goal - obj), -1, 1)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            break
    assert (info["status"], terminated, info["is_success"]) == ("success", True, True)
    assert total > env.config.reward.success  # plus the shaping: reach, hold, release, carry
    env.close()
