"""The robot-to-human path of the spine, end to end, with perception replaced by the truth: pick,
find the receiver with the laser, present handle first, wait for the pull, let go."""
import pytest

from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.sim.scenes import SCENES

pytestmark = [pytest.mark.sim, pytest.mark.episode]


def test_the_oracle_hands_the_hammer_over_handle_first():
    spec = EpisodeSpec(scene_name="robot-to-human-hammer", scene=SCENES.get("robot-to-human-hammer"), seed=0, max_sim_s=40)
    out = run_episode(spec, lambda: POLICIES.get("oracle-r2h").build())
    assert out.status is EpisodeStatus.SUCCESS, out.reason
    phases = [e for _, e in out.events]
    for phase in ("reach", "descend", "close", "lift", "confirm_hold", "present", "wait_take", "open", "back_out", "home"):
        assert phase in phases
    assert "the receiver pulls" in phases  # released on the receiver's pull, not on a timer
    r2h = out.metrics["r2h"]
    assert r2h["orientation"]["correct"] and r2h["orientation"]["part"] == "handle"
    assert 0 < r2h["time_to_handover_s"] < 40
    assert out.max_human_force_n < SCENES.get("robot-to-human-hammer").contact_force_limit_n
