"""The handover spine on the simulated arm: a nominal handover through every shared phase, the
safety reaction when the robot is sent into the giver's palm, and hand-in mode."""
from dataclasses import replace

import numpy as np
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode, task_of
from handoverkit.bench.oracle import OracleParallelJaw
from handoverkit.control.handover import GraspPlan, HandoverSpine, HandoverStrategy, Phase, SpineConfig
from handoverkit.control.robots.base import Indicator
from handoverkit.control.robots.sim import SimRobot
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, matrix_to_quat
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.core.unreachable import UnreachableError
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim

# Tool z along world +x (toward the giver), jaws closing horizontally.
FORWARD = tuple(matrix_to_quat(np.column_stack([[0, 0, -1], [0, 1, 0], [1, 0, 0]]).astype(float)))


@pytest.mark.episode
def test_a_nominal_oracle_handover_passes_every_shared_phase_in_order():
    spec = EpisodeSpec(scene_name="pinch-banana", scene=SCENES.get("pinch-banana"), seed=0)
    out = run_episode(spec, OracleParallelJaw)
    assert out.status is EpisodeStatus.SUCCESS, out.reason
    phases = [e[1] for e in out.events]
    expected = ["perceive", "reach", "settle", "approach", "close", "confirm_hold", "wait_release", "release sensed",
                "let_go", "back_out", "hold_home", "carry", "deliver"]
    assert [p for p in phases if p in expected] == expected
    sensing = out.metrics["sensing"]
    assert sensing["release_decision_correct"] is True
    assert sensing["hold_agree"] >= 0.95 * sensing["hold_periods"]


class _HoldsStill(OracleParallelJaw):
    spine = replace(OracleParallelJaw.spine, pull_m=0.0)


@pytest.mark.episode
def test_a_giver_who_lets_go_when_pulled_is_pulled_and_lets_go():
    base = SCENES.get("pinch-banana")
    scene = replace(base, giver=replace(base.giver, release_pull_n=2.0))
    spec = EpisodeSpec(scene_name="pinch-banana", scene=scene, seed=0, max_sim_s=25.0)
    pulled = run_episode(spec, OracleParallelJaw)
    assert OracleParallelJaw.spine.pull_m > 0 and pulled.status is EpisodeStatus.SUCCESS, pulled.reason
    still = run_episode(spec, _HoldsStill)  # closed and holding still: the giver never feels a pull
    assert still.status is EpisodeStatus.GRASP_FAILURE and "did not let go" in still.reason


class _IntoThePalm(HandoverStrategy):
    """A wrong plan on purpose: the approach drives the tool into the giver's palm."""

    name = "into-the-palm"
    effector_kind = EffectorKind.PARALLEL_JAW
    # Motions would pause at half the limit (the default safety_fraction): disabled here so that the
    # hard limit itself is tested.
    spine = SpineConfig(settle_s=0.0, safety_fraction=1.0)

    def __init__(self, palm_position_m):
        self.palm = np.asarray(palm_position_m)

    def observe(self, robot, motion):
        return True

    def plan(self, robot):
        pre = Pose(position_m=tuple(self.palm - [0.25, 0.0, 0.0]), quat_wxyz=FORWARD)
        return GraspPlan(pregrasp=pre, preshape=SetClosure(closure=0.0), object_center_m=tuple(self.palm))

    def begin_approach(self, robot, motion):
        motion.start(Pose(position_m=tuple(self.palm + [0.05, 0.0, 0.0]), quat_wxyz=FORWARD), 0.05)

    def approach(self, robot, motion):
        motion.follow()
        return False

    def close_hand(self, robot, motion):
        return True


def _run(world, robot, spine, task, max_s, on_period=None):
    spine.reset(robot, task)
    while spine.phase is not Phase.ENDED and world.time_s < max_s:
        spine.act(robot)
        robot.tick()
        if on_period is not None:
            on_period()


def test_motions_pause_while_the_force_is_above_half_the_limit():
    cfg = replace(SCENES.get("multi-finger-marker"), cameras=(), contact_force_limit_n=30.0)
    world = SimWorld(build_scene(cfg), seed=0)
    robot = SimRobot(world)
    palm = world.data.xpos[world.model.body("giver/palm").id].copy()
    strategy = _IntoThePalm(palm)
    strategy.spine = SpineConfig(settle_s=0.0)
    spine = HandoverSpine(strategy)
    forces = []
    _run(world, robot, spine, task_of(cfg), 8.0, lambda: forces.append(world.human_contact_force_n()))
    assert max(forces) > 5.0, "the robot never touched the palm"
    assert max(forces) < 30.0, "the force reached the limit although motions pause at half of it"
    world.close()


def test_pressing_into_the_palm_is_stopped_and_yielded_within_one_control_period():
    cfg = replace(SCENES.get("multi-finger-marker"), cameras=(), contact_force_limit_n=30.0)
    world = SimWorld(build_scene(cfg), seed=0)
    robot = SimRobot(world)
    palm = world.data.xpos[world.model.body("giver/palm").id].copy()
    spine = HandoverSpine(_IntoThePalm(palm))
    forces, phases = [], []
    _run(world, robot, spine, task_of(cfg), 15.0,
         lambda: (forces.append(world.human_contact_force_n()), phases.append(spine.phase)))
    over = np.array(forces) > 30.0
    assert over.any(), "the robot never pressed into the palm"
    first = int(np.argmax(over))
    # The force measured after period `first` is what the spine reads at the start of the next one.
    assert phases[first + 1] is Phase.BACK_OFF, "the spine did not stop in the period it sensed the force"
    longest = run = 0
    for o in over:
        run = run + 1 if o else 0
        longest = max(longest, run)
    assert longest <= 1, f"the force stayed above the limit for {longest} control periods"
    assert spine.report.failure is EpisodeStatus.HUMAN_CONTACT
    assert any("backed off" in e[1] for e in spine.report.events)
    world.close()


class _OutOfReach(_IntoThePalm):
    name = "out-of-reach"
    spine = SpineConfig(hand_in=True, hand_in_timeout_s=3.0)

    def plan(self, robot):
        raise UnreachableError("the grasp is out of reach", closest=self.closest, preshape=SetClosure(closure=0.0))


def test_an_unreachable_grasp_in_hand_in_mode_waits_at_the_closest_pose_then_ends_defined():
    cfg = replace(SCENES.get("pinch-banana"), cameras=())
    world = SimWorld(build_scene(cfg), seed=0)
    robot = SimRobot(world)
    strategy = _OutOfReach(np.zeros(3))
    home = np.asarray(robot.tool_pose().position_m)
    strategy.closest = Pose(position_m=tuple(home + [0.15, 0.0, 0.0]), quat_wxyz=robot.tool_pose().quat_wxyz)
    spine = HandoverSpine(strategy)
    shown = []
    _run(world, robot, spine, task_of(cfg), 10.0, lambda: shown.append(robot.indicator))
    assert "hand_in" in [e[1] for e in spine.report.events]
    assert Indicator.WAITING_FOR_HUMAN in shown
    assert np.linalg.norm(np.subtract(robot.tool_pose().position_m, strategy.closest.position_m)) < 0.02
    assert spine.report.failure is EpisodeStatus.PLANNING_FAILURE and "nothing was handed in" in spine.report.reason
    world.close()


class _MissesFirst(OracleParallelJaw):
    """The oracle, but its first grasp closes 12 cm above the object, on nothing."""

    name = "misses-first"
    spine = replace(OracleParallelJaw.spine, max_attempts=2)
    plans = 0

    def plan(self, robot):
        plan = super().plan(robot)
        self.plans += 1
        self.frozen = None  # the approach freezes its goal anew on each try
        if self.plans == 1:
            obj = self.world.ground_truth().object_pose.matrix
            up = np.eye(4)
            up[2, 3] = 0.12
            self.offset_obj = np.linalg.inv(obj) @ up @ obj @ self.offset_obj
        return plan


class _NeverPlans(OracleParallelJaw):
    name = "never-plans"
    spine = replace(OracleParallelJaw.spine, max_attempts=3)

    def plan(self, robot):
        from handoverkit.core.errors import PlanningError

        raise PlanningError("no grasp on purpose")


@pytest.mark.episode
def test_a_grasp_that_holds_nothing_is_tried_again_from_perception():
    spec = EpisodeSpec(scene_name="pinch-banana", scene=SCENES.get("pinch-banana"), seed=0)
    out = run_episode(spec, _MissesFirst)
    assert out.status is EpisodeStatus.SUCCESS, out.reason
    names = [e[1] for e in out.events]
    assert names.count("approach") == 2 and names.count("perceive") == 2
    failed = names.index("try 1 failed: the hand closed but senses no object in it")
    assert names[failed + 1] == "retry" and names.index("retry") < names.index("perceive", failed) < names.index("carry")


@pytest.mark.episode
def test_tries_are_counted_and_the_last_failure_ends_the_run():
    spec = EpisodeSpec(scene_name="pinch-banana", scene=SCENES.get("pinch-banana"), seed=0)
    out = run_episode(spec, _NeverPlans)
    assert out.status is EpisodeStatus.PLANNING_FAILURE and out.reason == "no grasp on purpose (try 3 of 3)"
    names = [e[1] for e in out.events]
    assert names.count("try 1 failed: no grasp on purpose") == 1 and names.count("perceive") == 3
    with pytest.raises(ConfigError, match="max_attempts"):
        SpineConfig(max_attempts=0)


class _AtThePalm(_IntoThePalm):
    """Goes to the palm and waits there, jaws open: the giver then pushes into the tool."""

    def begin_approach(self, robot, motion):
        motion.start(Pose(position_m=tuple(self.palm - [0.06, 0.0, 0.0]), quat_wxyz=FORWARD), 0.05)


def _pushed_by_the_giver(yield_fraction):
    """The giver's forearm (kinematic) moves 4 cm/s toward a tool that waits in front of its palm."""
    cfg = replace(SCENES.get("multi-finger-marker"), cameras=())
    world = SimWorld(build_scene(cfg), seed=0)
    robot = SimRobot(world)
    palm = world.data.xpos[world.model.body("giver/palm").id].copy()
    strategy = _AtThePalm(palm)
    strategy.spine = SpineConfig(settle_s=0.0, yield_fraction=yield_fraction)
    spine = HandoverSpine(strategy)
    forces = []

    def period():
        if world.time_s > 4.0:
            world.giver_offset_m[0] = max(world.giver_offset_m[0] - 0.04 * world.dt, -0.12)
        forces.append(world.human_contact_force_n())

    _run(world, robot, spine, task_of(cfg), 9.0, period)
    world.close()
    return np.array(forces), spine


def test_the_arm_yields_to_a_giver_who_pushes_into_it():
    forces, spine = _pushed_by_the_giver(0.6)
    assert forces.max() > 0.5 * 140.0, "the giver never pressed on the tool"
    assert forces.max() < 140.0, f"{forces.max():.0f} N on the giver: the arm did not give way"
    assert spine.yields >= 1 and any(e[1].startswith("yield") for e in spine.report.events)
    assert spine.report.failure is not EpisodeStatus.HUMAN_CONTACT


def test_without_the_yield_the_same_push_passes_the_limit():
    """The test above can fail: a stiff hold (yield only at the limit) lets the push through."""
    forces, spine = _pushed_by_the_giver(1.0)
    assert forces.max() > 140.0
    assert spine.report.failure is EpisodeStatus.HUMAN_CONTACT


def test_yield_and_near_person_settings_are_checked():
    with pytest.raises(ConfigError, match="yield_fraction"):
        SpineConfig(yield_fraction=0.0)
    with pytest.raises(ConfigError, match="near_person"):
        SpineConfig(near_person_speed_mps=0.0)
