"""The human-to-robot judge on a world where nothing moves: a robot that says it is finished while
the giver still holds the object came back without it."""
import pytest

from handoverkit.bench.judges.human_to_robot import LOST_GRASP_S, HumanToRobotJudge
from handoverkit.control.handover import PolicyReport
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import GiverState, SimWorld

pytestmark = pytest.mark.sim


def _judge_for(seconds, finished):
    world = SimWorld(build_scene(SCENES.get("pinch-banana")))
    judge, report = HumanToRobotJudge(world), PolicyReport()
    report.finished = finished
    report.phase = "deliver" if finished else "approach"
    verdict = None
    while world.time_s < seconds and verdict is None:
        world.step()
        verdict = judge.step(report)
    return world, verdict


def test_a_robot_finished_without_the_object_the_giver_holds_is_a_grasp_failure():
    world, verdict = _judge_for(1.0, finished=True)
    assert world.giver_state is GiverState.HOLDING
    assert verdict is not None and verdict[0] is EpisodeStatus.GRASP_FAILURE and "giver still holds" in verdict[1]
    assert world.time_s > LOST_GRASP_S


def test_an_unfinished_robot_is_not_judged_while_the_giver_holds():
    _, verdict = _judge_for(1.0, finished=False)
    assert verdict is None


def test_a_report_always_finished_outside_a_delivery_is_not_judged_so():
    world = SimWorld(build_scene(SCENES.get("pinch-banana")))
    judge, report = HumanToRobotJudge(world), PolicyReport(finished=True)  # as the Gymnasium environments report
    for _ in range(500):
        world.step()
        assert judge.step(report) is None
