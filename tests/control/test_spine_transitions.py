"""Every transition of the handover spine, driven by a scripted strategy on the kinematic
`FakeRobot`: no MuJoCo world, no MediaPipe, a few seconds for the whole file.

The fake tracks every tool set-point exactly, so each phase's motion can be read back from the
robot's command record; hold, release, pushes, pulls and contact forces are scripted inputs."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from handoverkit.control.handover import GraspPlan, HandoverSpine, HandoverStrategy, Motion, Phase, SpineConfig
from handoverkit.control.robots.base import HandoverTask, Indicator, Robot
from handoverkit.control.robots.fake import HOME_TOOL_POSE, FakeRobot
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.errors import PerceptionError, PlanningError, SensorError
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.core.unreachable import UnreachableError

DOWN = (0.0, 1.0, 0.0, 0.0)  # tool z along -world z: the approach goes down, backing out goes up
PREGRASP = Pose(position_m=(0.5, 0.0, 0.3), quat_wxyz=DOWN)
GRASP = Pose(position_m=(0.5, 0.0, 0.25), quat_wxyz=DOWN)
OBJECT_M = (0.5, 0.0, 0.23)  # 2 cm past the tool point at the grasp: (0, 0, 0.02) in the tool frame
PRESENT_AT = Pose(position_m=(0.45, -0.15, 0.35), quat_wxyz=DOWN)
LIMIT_N = 20.0
TASK = HandoverTask(goal_position_m=(0.3, 0.3, 0.4), goal_radius_m=0.15, contact_force_limit_n=LIMIT_N)
FAST = SpineConfig(settle_s=0.05, perception_timeout_s=0.3, confirm_timeout_s=0.1, release_timeout_s=0.4,
                   open_wait_s=0.05, sensor_timeout_s=0.1, take_timeout_s=0.4, hand_in_timeout_s=0.4)
# The names a phase is logged under (RETREAT and robot-to-human's way home under their labels).
PHASE_EVENTS = {"perceive", "reach", "settle", "approach", "close", "lift", "confirm_hold", "wait_release", "let_go",
                "home", "back_out", "hold_home", "carry", "deliver", "present", "wait_take", "open", "hand_in",
                "back_off", "retry"}
PICK = ["perceive", "reach", "settle", "approach", "close", "confirm_hold"]
RELEASE = np.array([0.0, 0.0, 2.0])  # the giver lets go: the object's weight arrives at the wrist
ZERO = np.zeros(3)


class Scripted(HandoverStrategy):
    """Ready after `ready_after` frames; plans raise the `plan_errors` in turn, then give PREGRASP;
    the approach goes straight down to GRASP; the closure commands 1 and takes 20 ms."""

    name = "scripted"

    def __init__(self, *, ready_after: int = 0, plan_errors: tuple[Exception, ...] = (), camera: str | None = None,
                 robot_to_human: bool = False, presentation: Pose | Exception = PRESENT_AT) -> None:
        self.ready_after, self.plan_errors, self.camera = ready_after, list(plan_errors), camera
        self.robot_to_human, self.presentation = robot_to_human, presentation
        self.observed = self.planned = self.approached = 0

    def start(self, robot: Robot, task: HandoverTask) -> None:
        self.trace = []

    def observe(self, robot: Robot, motion: Motion) -> bool:
        if self.camera is not None:
            robot.camera(self.camera).read()
        self.observed += 1
        return self.observed > self.ready_after

    def plan(self, robot: Robot) -> GraspPlan:
        self.planned += 1
        if self.plan_errors:
            raise self.plan_errors.pop(0)
        return GraspPlan(pregrasp=PREGRASP, preshape=SetClosure(closure=0.0), object_center_m=OBJECT_M)

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        motion.start(GRASP, 0.1)

    def approach(self, robot: Robot, motion: Motion) -> bool:
        self.approached += 1
        if self.camera is not None:  # visual servoing: a camera read every period
            robot.camera(self.camera).read()
        return motion.follow()

    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        robot.command_effector(SetClosure(closure=1.0))
        return motion.elapsed_s >= 0.02

    def presentation_pose(self, robot: Robot, object_in_tool_m: np.ndarray) -> Pose:
        if isinstance(self.presentation, Exception):
            raise self.presentation
        return self.presentation


class FlakyCamera:
    """A 4 x 4 camera whose reads fail while `failing` is set."""

    name = "front"

    def __init__(self) -> None:
        self.failing = False
        intrinsics = CameraIntrinsics(width_px=4, height_px=4, fx_px=4.0, fy_px=4.0, cx_px=2.0, cy_px=2.0)
        self.frame = RGBDFrame(rgb=np.zeros((4, 4, 3), np.uint8), depth_m=np.ones((4, 4), np.float32),
                               intrinsics=intrinsics, T_world_camera=Pose(position_m=(1.0, 0.0, 0.5)))

    def read(self) -> RGBDFrame:
        if self.failing:
            raise SensorError("camera 'front' gave no frame")
        return self.frame

    def close(self) -> None:
        pass


def episode(strategy: Scripted | None = None, config: SpineConfig = FAST, *, holding: bool = True,
            kind: EffectorKind = EffectorKind.PARALLEL_JAW, camera: FlakyCamera | None = None
            ) -> tuple[HandoverSpine, FakeRobot]:
    robot = FakeRobot(kind=kind, cameras=None if camera is None else {camera.name: camera})
    robot.holding = holding
    spine = HandoverSpine(strategy or Scripted(), config)
    spine.reset(robot, TASK)
    return spine, robot


def run(spine: HandoverSpine, robot: FakeRobot, until: Callable[[], bool] | None = None, max_s: float = 5.0) -> bool:
    """Step until `until()` (True) or the end of the run (then whether `until` was None)."""
    end = robot.time_s + max_s
    while spine.phase is not Phase.ENDED and robot.time_s < end:
        spine.act(robot)
        robot.tick()
        if until is not None and until():
            return True
    return until is None


def in_phase(spine: HandoverSpine, *names: str) -> Callable[[], bool]:
    return lambda: spine.report.phase in names


def phases(spine: HandoverSpine) -> list[str]:
    return [name for _, name in spine.report.events if name in PHASE_EVENTS]


def notes(spine: HandoverSpine) -> list[str]:
    return [name for _, name in spine.report.events if name not in PHASE_EVENTS]


def entered_s(spine: HandoverSpine, name: str, nth: int = 0) -> float:
    return [t for t, n in spine.report.events if n == name][nth]


def tool_targets(robot: FakeRobot, t0: float = 0.0, t1: float = np.inf) -> list[Pose]:
    """The tool set-points commanded from t0 to t1 (event times are rounded to 0.1 ms)."""
    return [args[0] for t, args in robot.calls("track_tool") if t0 - 1e-6 <= t <= t1 + 1e-6]


def near(a: Pose | tuple[float, ...], b: tuple[float, ...], tol: float = 1e-6) -> bool:
    p = a.position_m if isinstance(a, Pose) else a
    return float(np.linalg.norm(np.subtract(p, b))) < tol


def release_after(robot: FakeRobot, delay_s: float) -> None:
    """The giver lets go `delay_s` from now."""
    t_release = robot.time_s + delay_s
    robot.wrist_force = lambda t: RELEASE if t >= t_release else ZERO


def delivered(kind: EffectorKind = EffectorKind.PARALLEL_JAW, config: SpineConfig = FAST) -> tuple[HandoverSpine, FakeRobot]:
    spine, robot = episode(config=config, kind=kind)
    assert run(spine, robot, in_phase(spine, "wait_release"))
    release_after(robot, 0.1)
    assert run(spine, robot, in_phase(spine, "deliver"))
    return spine, robot


# ---- human to robot, every phase in order ---------------------------------------------------------
@pytest.mark.parametrize("kind", [EffectorKind.PARALLEL_JAW, EffectorKind.SOFT])
def test_a_nominal_handover_passes_every_phase_in_order_to_the_goal(kind):
    spine, robot = delivered(kind)
    assert phases(spine) == [*PICK, "wait_release", "let_go", "home", "hold_home", "carry", "deliver"]
    assert "release sensed" in notes(spine)
    assert spine.report.finished and spine.report.failure is None
    # the object's centre, 2 cm past the tool point along the tool z (down), is at the goal
    assert near(robot.tool_pose(), (0.3, 0.3, 0.42))
    assert [i for _, i in robot.indicators][:3] == [Indicator.READY, Indicator.MOVING, Indicator.MOVING]
    assert Indicator.WAITING_FOR_HUMAN in [i for _, i in robot.indicators]


@pytest.fixture(scope="module")
def nominal() -> tuple[HandoverSpine, FakeRobot]:
    return delivered()


def _reached_pregrasp(spine, robot, t):
    return near(tool_targets(robot, t1=t)[-1], PREGRASP.position_m)


def _tared_at_settle_end(spine, robot, t):
    (t_tare, (tare,)), = robot.calls("set_wrist_tare")
    return t_tare == pytest.approx(t, abs=1e-6) and np.array_equal(tare, ZERO) and t - entered_s(spine, "settle") >= FAST.settle_s - 0.003


def _at_the_grasp(spine, robot, t):
    return near(tool_targets(robot, t1=t)[-1], GRASP.position_m)


def _closed(spine, robot, t):
    return [a[0] for u, a in robot.calls("command_effector") if u <= t][-1] == SetClosure(closure=1.0)


def _hold_sensed(spine, robot, t):
    # the jaw stalls at 3.2 cm: a stall over 30 ms, then debounced over 30 ms, within the 0.1 s timeout
    return 0.06 <= t - entered_s(spine, "confirm_hold") < FAST.confirm_timeout_s


def _after_the_release(spine, robot, t):
    # release_after(robot, 0.1): the jump of the wrist force, debounced over 20 ms
    return 0.12 <= t - entered_s(spine, "wait_release") < 0.13


def _at_once(after):
    return lambda spine, robot, t: t - entered_s(spine, after) < 0.005  # let_go_wait_s = home_hold_s = 0


def _home_reached(spine, robot, t):
    return near(tool_targets(robot, t1=t)[-1], HOME_TOOL_POSE.position_m)


def _carry_to_goal(spine, robot, t):
    return near(tool_targets(robot, t1=t)[-1], (0.3, 0.3, 0.42))


NOMINAL = [("perceive", "reach", lambda s, r, t: s.strategy.planned == 1),
           ("reach", "settle", _reached_pregrasp), ("settle", "approach", _tared_at_settle_end),
           ("approach", "close", _at_the_grasp), ("close", "confirm_hold", _closed),
           ("confirm_hold", "wait_release", _hold_sensed), ("wait_release", "let_go", _after_the_release),
           ("let_go", "home", _at_once("let_go")), ("home", "hold_home", _home_reached),
           ("hold_home", "carry", _at_once("hold_home")), ("carry", "deliver", _carry_to_goal)]


@pytest.mark.parametrize("before, after, when", NOMINAL, ids=[f"{a}->{b}" for a, b, _ in NOMINAL])
def test_each_nominal_transition_happens_when_its_condition_holds(nominal, before, after, when):
    spine, robot = nominal
    names = phases(spine)
    i = names.index(before)
    assert names[i + 1] == after
    assert when(spine, robot, entered_s(spine, after))


def test_perceive_observes_once_a_perception_period_at_home_until_ready():
    spine, robot = episode(Scripted(ready_after=3))
    assert run(spine, robot, in_phase(spine, "reach"))
    assert spine.strategy.observed == 4 and spine.strategy.planned == 1
    assert entered_s(spine, "reach") == pytest.approx(3 * FAST.perception_period_s, abs=0.003)
    servoed = robot.calls("servo_joints")
    assert len(servoed) >= 70 and all(np.array_equal(q, robot.home_joints_rad) for _, (q,) in servoed)
    assert robot.calls("command_effector")[0][1] == (SetClosure(closure=0.0),)  # the plan's preshape with the reach


def test_a_lift_after_the_closure_raises_the_object_then_confirms_the_hold():
    spine, robot = episode(config=replace(FAST, lift_m=0.05))
    assert run(spine, robot, in_phase(spine, "confirm_hold"))
    assert phases(spine)[-3:] == ["close", "lift", "confirm_hold"]
    assert near(robot.tool_pose(), (0.5, 0.0, 0.30))
    # after a lift a steady load with no lateral pull is a release: nobody else holds the object
    assert run(spine, robot, in_phase(spine, "deliver"))
    assert "release sensed" in notes(spine)


def test_without_a_lift_a_steady_load_is_no_release():
    spine, robot = episode()
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE and "did not let go within" in spine.report.reason
    assert phases(spine) == [*PICK, "wait_release"]


# ---- failures that end the run ----------------------------------------------------------------------
def test_perception_that_never_gets_ready_ends_in_perception_failure_at_the_timeout():
    spine, robot = episode(Scripted(ready_after=10**6))
    run(spine, robot)
    assert spine.phase is Phase.ENDED and phases(spine) == ["perceive"]
    assert spine.report.failure is EpisodeStatus.PERCEPTION_FAILURE
    assert spine.report.reason.startswith("nothing to plan from within 0.3 s")
    assert robot.time_s == pytest.approx(0.3, abs=0.005) and spine.strategy.planned == 0
    assert robot.calls("stop") and robot.indicators[-1][1] is Indicator.STOPPED


def test_a_planning_error_on_the_last_try_ends_in_planning_failure():
    spine, robot = episode(Scripted(plan_errors=(PlanningError("no grasp on purpose"),)))
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.PLANNING_FAILURE and spine.report.reason == "no grasp on purpose"
    assert phases(spine) == ["perceive"] and not robot.calls("command_effector")


def test_a_planning_error_with_tries_left_perceives_again_without_moving():
    spine, robot = episode(Scripted(plan_errors=(PlanningError("no grasp on purpose"),)), replace(FAST, max_attempts=2))
    assert run(spine, robot, in_phase(spine, "reach"))
    assert phases(spine) == ["perceive", "perceive", "reach"]
    assert notes(spine) == ["try 1 failed: no grasp on purpose"] and spine.tries == 1
    assert robot.calls("command_effector")[0][0] == pytest.approx(entered_s(spine, "reach"), abs=1e-6)  # none before


def test_the_last_of_several_failed_plans_says_which_try_it_was():
    errors = tuple(PlanningError("no grasp on purpose") for _ in range(3))
    spine, robot = episode(Scripted(plan_errors=errors), replace(FAST, max_attempts=3))
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.PLANNING_FAILURE
    assert spine.report.reason == "no grasp on purpose (try 3 of 3)" and phases(spine) == ["perceive"] * 3


def test_an_unreachable_grasp_without_hand_in_ends_in_planning_failure():
    closest = Pose(position_m=(0.6, 0.0, 0.3), quat_wxyz=DOWN)
    spine, robot = episode(Scripted(plan_errors=(UnreachableError("too far", closest, SetClosure(closure=0.2)),)))
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.PLANNING_FAILURE and spine.report.reason == "too far"
    assert "hand_in" not in phases(spine)


@pytest.mark.parametrize("kind", [EffectorKind.PARALLEL_JAW, EffectorKind.SOFT])
def test_a_hand_that_closes_on_nothing_ends_in_grasp_failure_at_the_confirm_timeout(kind):
    spine, robot = episode(holding=False, kind=kind)
    run(spine, robot)
    assert phases(spine) == PICK
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE
    assert spine.report.reason == "the hand closed but senses no object in it"
    assert robot.time_s - entered_s(spine, "confirm_hold") == pytest.approx(FAST.confirm_timeout_s, abs=0.005)
    assert spine.believed_held is False


def test_a_hold_lost_while_waiting_for_the_release_ends_in_grasp_failure():
    spine, robot = episode()
    assert run(spine, robot, in_phase(spine, "wait_release"))
    t_slip = robot.time_s + 0.1
    robot.holding = lambda t: t < t_slip
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE
    assert spine.report.reason == "the grasp was lost before the giver let go"
    assert t_slip < robot.time_s < t_slip + 0.05  # the hold sensing's debounce, not the release timeout


# ---- another try ------------------------------------------------------------------------------------
def test_a_failed_try_opens_backs_out_goes_home_and_perceives_again():
    spine, robot = episode(config=replace(FAST, max_attempts=2), holding=False)
    assert run(spine, robot, in_phase(spine, "retry"))
    t_retry = robot.time_s
    robot.holding = True  # the second grasp holds
    assert run(spine, robot, lambda: phases(spine).count("reach") == 2)
    assert phases(spine) == [*PICK, "retry", "perceive", "reach"]
    assert "try 1 failed: the hand closed but senses no object in it" in notes(spine)
    t_open, (preshape,) = robot.calls("command_effector")[-2]  # the plan's preshape opens the hand at the retry
    assert preshape == SetClosure(closure=0.0) and t_open == pytest.approx(t_retry - robot.control_period_s)
    after = tool_targets(robot, t_retry, entered_s(spine, "perceive", 1))
    backed_out = (0.5, 0.0, GRASP.position_m[2] + FAST.back_out_m)  # along the tool axis reversed (up)
    first_out = next(i for i, p in enumerate(after) if near(p, backed_out))
    assert all(near(p, GRASP.position_m, 1e-3) for p in after[:10])  # the hand opens still
    assert all(p.position_m[:2] == pytest.approx((0.5, 0.0)) for p in after[:first_out])
    assert near(after[-1], HOME_TOOL_POSE.position_m)
    assert run(spine, robot, in_phase(spine, "wait_release"))
    release_after(robot, 0.1)
    assert run(spine, robot, in_phase(spine, "deliver"))
    assert spine.report.failure is None and spine.tries == 1


# ---- robot to human ---------------------------------------------------------------------------------
def test_robot_to_human_presents_waits_for_the_pull_opens_backs_out_and_goes_home():
    spine, robot = episode(Scripted(robot_to_human=True))
    assert run(spine, robot, in_phase(spine, "wait_take"))
    assert near(robot.tool_pose(), PRESENT_AT.position_m)
    assert run(spine, robot, lambda: len(robot.calls("set_wrist_tare")) == 2)  # tared once still at the receiver
    assert spine.report.phase == "wait_take"
    robot.wrist_force = np.array([4.0, 0.0, 0.0])  # the receiver pulls
    assert run(spine, robot, in_phase(spine, "home"))
    assert spine.report.finished and spine.report.failure is None
    assert phases(spine) == [*PICK, "present", "wait_take", "open", "back_out", "home"]
    assert "present along a straight tool line" in notes(spine) and "the receiver pulls" in notes(spine)
    t_open = entered_s(spine, "open")
    assert [a for t, a in robot.calls("command_effector") if t >= t_open - 1e-6] == [(SetClosure(closure=0.0),)]
    assert entered_s(spine, "open") - entered_s(spine, "the receiver pulls") < 0.003
    assert max(p.position_m[2] for p in tool_targets(robot, t_open)) == pytest.approx(0.35 + FAST.back_out_m)
    run(spine, robot, max_s=2.0)
    assert near(robot.tool_pose(), HOME_TOOL_POSE.position_m) and spine.report.phase == "home"


def test_robot_to_human_without_a_pull_ends_in_timeout():
    spine, robot = episode(Scripted(robot_to_human=True))
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.TIMEOUT and "did not take the object" in spine.report.reason
    assert phases(spine)[-2:] == ["present", "wait_take"]


@pytest.mark.parametrize("presentation, status, reason", [
    (PerceptionError("no receiver in the scan"), EpisodeStatus.PERCEPTION_FAILURE, "no receiver in the scan"),
    (PlanningError("no reachable orientation"), EpisodeStatus.PLANNING_FAILURE, "no reachable orientation"),
    (Pose(position_m=(1.5, 0.0, 0.5), quat_wxyz=DOWN), EpisodeStatus.PLANNING_FAILURE, "out of the arm's reach"),
], ids=["no-receiver", "no-pose", "beyond-reach"])
def test_robot_to_human_without_a_presentation_pose_ends_defined(presentation, status, reason):
    spine, robot = episode(Scripted(robot_to_human=True, presentation=presentation))
    run(spine, robot)
    assert spine.report.failure is status and reason in spine.report.reason
    assert phases(spine) == [*PICK, "present"] if isinstance(presentation, Pose) else PICK


def test_robot_to_human_an_object_slipping_on_the_way_ends_in_grasp_failure():
    spine, robot = episode(Scripted(robot_to_human=True))
    assert run(spine, robot, in_phase(spine, "present"))
    robot.holding = False
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE and "slipped" in spine.report.reason


def test_robot_to_human_a_hold_gone_while_waiting_for_the_take_opens_the_hand():
    spine, robot = episode(Scripted(robot_to_human=True))
    assert run(spine, robot, in_phase(spine, "wait_take"))
    robot.holding = False  # taken with a twist
    assert run(spine, robot, in_phase(spine, "open"))
    assert "the hold is no longer sensed: opening" in notes(spine) and spine.report.failure is None


# ---- hand-in ----------------------------------------------------------------------------------------
CLOSEST = Pose(position_m=(0.45, 0.0, 0.35), quat_wxyz=DOWN)


def _hand_in() -> tuple[HandoverSpine, FakeRobot]:
    unreachable = UnreachableError("the grasp is out of reach", CLOSEST, SetClosure(closure=0.3))
    return episode(Scripted(plan_errors=(unreachable,)), replace(FAST, hand_in=True))


def test_an_unreachable_grasp_in_hand_in_mode_waits_at_the_closest_pose_and_closes_on_a_push():
    spine, robot = _hand_in()
    assert run(spine, robot, lambda: bool(robot.calls("set_wrist_tare")))  # arrived, tared
    assert phases(spine) == ["perceive", "hand_in"] and near(robot.tool_pose(), CLOSEST.position_m)
    assert robot.calls("command_effector")[0][1] == (SetClosure(closure=0.3),)
    assert robot.indicators[-1][1] is Indicator.WAITING_FOR_HUMAN
    robot.wrist_force = np.array([0.0, 0.0, -4.0])  # the person pushes the object in
    assert run(spine, robot, in_phase(spine, "confirm_hold"))
    assert phases(spine) == ["perceive", "hand_in", "close", "confirm_hold"]
    assert "the person put the object into the hand" in notes(spine) and spine.strategy.approached == 0


def test_hand_in_with_nothing_handed_in_ends_in_planning_failure():
    spine, robot = _hand_in()
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.PLANNING_FAILURE and "nothing was handed in" in spine.report.reason
    assert phases(spine) == ["perceive", "hand_in"]


# ---- the safety monitors ----------------------------------------------------------------------------
def _in_reach() -> tuple[HandoverSpine, FakeRobot]:
    spine, robot = episode()
    assert run(spine, robot, lambda: spine.report.phase == "reach" and robot.time_s - entered_s(spine, "reach") > 0.1)
    return spine, robot


def test_a_force_above_the_limit_stops_yields_backs_off_and_ends_in_human_contact():
    spine, robot = _in_reach()
    t_hit = robot.time_s
    robot.contact_force = lambda t: 25.0 if t < t_hit + 0.05 else 0.0
    tool_at_hit = robot.tool_pose()
    spine.act(robot)  # the period that senses it
    assert spine.phase is Phase.BACK_OFF and spine.report.failure is EpisodeStatus.HUMAN_CONTACT
    assert [m for t, m, _ in robot.commands if t == t_hit][:2] == ["stop", "yield_to_contact"]
    robot.tick()
    run(spine, robot)
    moving = {"track_tool", "servo_joints", "set_impedance"}
    assert not [m for t, m, _ in robot.commands if t_hit <= t < t_hit + 0.05 and m in moving]
    assert len(robot.calls("yield_to_contact")) >= 25
    assert spine.phase is Phase.ENDED and phases(spine)[-1] == "back_off"
    assert "backed off after excessive contact force on the human" in notes(spine)
    back = np.subtract(robot.tool_pose().position_m, tool_at_hit.position_m)
    assert back == pytest.approx([0.0, 0.0, FAST.back_off_m])  # along the approach reversed (up)
    assert spine.report.reason == "contact force on the human 25 N > 20 N"


def test_a_force_between_the_safety_and_yield_fractions_stops_the_motion_clock():
    spine, robot = _in_reach()
    t0, clock = robot.time_s, spine.motion.clock_s
    robot.contact_force = 0.55 * LIMIT_N
    run(spine, robot, max_s=0.1)
    held = tool_targets(robot, t0)
    assert len(held) >= 45 and all(p == held[0] for p in held)  # every set-point holds still
    assert spine.motion.clock_s == clock and spine.report.phase == "reach"
    assert not robot.calls("yield_to_contact") and spine.yields == 0
    robot.contact_force = 0.0
    assert run(spine, robot, in_phase(spine, "settle"))
    assert tool_targets(robot, t0 + 0.1)[0] != held[0]  # and goes on once the force is gone


def test_a_force_above_the_yield_fraction_yields_and_skips_the_phase_then_goes_on():
    spine, robot = _in_reach()
    t0 = robot.time_s
    robot.contact_force = lambda t: 15.0 if t < t0 + 0.05 else 0.0
    assert run(spine, robot, in_phase(spine, "settle"))
    during = [m for t, m, _ in robot.commands if t0 <= t < t0 + 0.05]
    assert set(during) == {"yield_to_contact"} and len(during) >= 24
    assert "yield: contact force on the person 15 N" in notes(spine) and spine.yields == 1
    assert spine.report.failure is None


def test_a_yield_that_lasts_during_the_reach_ends_the_try_in_grasp_failure():
    spine, robot = _in_reach()
    robot.contact_force = 15.0
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE and "reach was blocked by the person" in spine.report.reason


def test_a_person_who_keeps_pushing_the_reach_back_in_short_pushes_ends_the_try():
    spine, robot = _in_reach()
    t0 = robot.time_s
    # 40 ms pushes above the yield fraction, 40 ms apart: none lasts the 0.1 s, together they do
    robot.contact_force = lambda t: 15.0 if (t - t0) % 0.08 < 0.04 else 0.0
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE and "reach was blocked by the person" in spine.report.reason
    assert spine.yields >= 3 and robot.time_s - t0 < 0.4


def test_a_closed_hand_that_keeps_pressing_the_person_opens_and_ends_the_try():
    spine, robot = episode()
    assert run(spine, robot, in_phase(spine, "wait_release"))
    t0 = robot.time_s
    robot.contact_force = 15.0  # above the yield fraction, below the limit: a finger caught in the jaws
    run(spine, robot)
    assert spine.report.failure is EpisodeStatus.GRASP_FAILURE
    assert spine.report.reason.startswith("the closed hand pressed the person in the wait_release: 15 N")
    opened = [a for t, m, a in robot.commands if t >= t0 and m == "command_effector"]
    assert opened and opened[0] == (SetClosure(closure=0.0),)


# ---- sensor errors ----------------------------------------------------------------------------------
def test_a_camera_that_fails_while_perceiving_only_delays_the_plan():
    camera = FlakyCamera()
    camera.failing = True
    spine, robot = episode(Scripted(camera="front"), camera=camera)
    run(spine, robot, max_s=0.2)
    assert spine.report.phase == "perceive" and spine.report.failure is None
    # said once for each frame that failed (t = 0, 0.05, 0.1, 0.15 s), not every period
    assert notes(spine) == ["sensor error: camera 'front' gave no frame"] * 4
    camera.failing = False
    assert run(spine, robot, in_phase(spine, "reach"))


@pytest.mark.parametrize("failing_s, failure", [(0.05, None), (0.3, EpisodeStatus.PERCEPTION_FAILURE)])
def test_a_camera_failing_outside_perception_ends_the_run_after_the_sensor_timeout(failing_s, failure):
    camera = FlakyCamera()
    spine, robot = episode(Scripted(camera="front"), camera=camera)
    assert run(spine, robot, in_phase(spine, "approach"))
    t0 = robot.time_s
    camera.failing = True
    run(spine, robot, max_s=failing_s)
    camera.failing = False
    run(spine, robot, in_phase(spine, "wait_release"))
    assert spine.report.failure is failure
    if failure is None:
        assert phases(spine)[-3:] == ["close", "confirm_hold", "wait_release"]
    else:
        assert spine.report.reason.startswith("a sensor failed for 0.1 s")
        assert robot.time_s - t0 == pytest.approx(FAST.sensor_timeout_s, abs=0.006)


# ---- known faults of the spine (strict: each fails today; when it passes, the fault is fixed) ----------
def test_hand_in_after_a_failed_try_tares_at_the_waiting_pose_and_waits_for_a_push():
    spine, robot = episode(config=replace(FAST, hand_in=True, max_attempts=2), holding=False)
    assert run(spine, robot, in_phase(spine, "retry"))
    spine.strategy.plan_errors = [UnreachableError("the grasp is out of reach", CLOSEST, SetClosure(closure=0.3))]
    robot.wrist_force = np.array([0.0, 0.0, 4.0])  # a steady load from here on (the cable, the new pose): no push
    run(spine, robot)
    assert "the person put the object into the hand" not in notes(spine)
    assert spine.report.failure is EpisodeStatus.PLANNING_FAILURE and "nothing was handed in" in spine.report.reason


def test_a_second_try_that_holds_nothing_fails_at_the_confirm_hold():
    spine, robot = episode(config=replace(FAST, max_attempts=2))  # the first try holds, the giver never lets go
    assert run(spine, robot, in_phase(spine, "retry"))
    robot.holding = False
    run(spine, robot)
    assert spine.report.reason == "the hand closed but senses no object in it (try 2 of 2)"
    assert phases(spine)[-1] == "confirm_hold"


class _SparseCamera(Scripted):
    """An approach that needs a frame every 10th period (a 50 Hz camera in a 500 Hz loop)."""

    def approach(self, robot: Robot, motion: Motion) -> bool:
        self.approached += 1
        if self.approached % 10 == 0:
            robot.camera("front").read()
        motion.hold()
        return False


@pytest.mark.xfail(strict=True, reason="the sensor's failing time is reset by every period that reads no sensor, "
                                       "so a camera read less often than every period never times out")
def test_a_dead_camera_read_every_tenth_period_ends_the_run_after_the_sensor_timeout():
    camera = FlakyCamera()
    spine, robot = episode(_SparseCamera(camera="front"), camera=camera)
    assert run(spine, robot, in_phase(spine, "approach"))
    camera.failing = True
    run(spine, robot, max_s=1.0)  # ten times the sensor timeout
    assert spine.report.failure is EpisodeStatus.PERCEPTION_FAILURE


def test_a_person_still_pressing_below_the_limit_is_yielded_to_or_backed_away_from():
    spine, robot = _in_reach()
    t_hit = robot.time_s
    robot.contact_force = lambda t: 25.0 if t < t_hit + 0.01 else 15.0  # then 75 % of the limit, for good
    run(spine, robot, max_s=1.0)
    later = [m for t, m, _ in robot.commands if t > t_hit + 0.02]
    assert "yield_to_contact" in later or spine.phase is Phase.ENDED


def test_the_hand_in_move_peaks_at_its_speed():
    spine, robot = _hand_in()
    track = []
    while not robot.calls("set_wrist_tare") and robot.time_s < 10.0:
        spine.act(robot)
        robot.tick()
        track.append(np.asarray(robot.tool_pose().position_m))
    speeds = np.linalg.norm(np.diff(np.asarray(track), axis=0), axis=1) / robot.control_period_s
    cfg = spine.config
    assert speeds.max() == pytest.approx(min(cfg.near_person_speed_mps, cfg.transit_speed_mps, cfg.hand_in_speed_mps), rel=0.03)
