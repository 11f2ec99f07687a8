"""The spine's transition table: complete, every phase handled and reachable, changes checked."""
from __future__ import annotations

import pytest

from handoverkit.control.handover.phases import TRANSITIONS, Phase, allowed
from handoverkit.control.handover.spine import HANDLERS
from handoverkit.core.errors import SpineError


def test_every_phase_but_ended_has_one_handler():
    assert set(HANDLERS) == set(Phase) - {Phase.ENDED}
    assert set(TRANSITIONS) == set(Phase)


def test_every_phase_is_reachable_from_perceive():
    seen, todo = {Phase.PERCEIVE}, [Phase.PERCEIVE]
    while todo:
        for nxt in TRANSITIONS[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    assert seen == set(Phase) - {Phase.BACK_OFF, Phase.ENDED}  # those two: the monitors, from anywhere


@pytest.mark.parametrize("src", list(Phase))
def test_the_monitors_may_end_and_stop_any_phase(src):
    assert allowed(src, Phase.ENDED)
    assert allowed(src, Phase.BACK_OFF) is (src not in (Phase.BACK_OFF, Phase.ENDED))


@pytest.mark.parametrize(("src", "dst"), [(Phase.PERCEIVE, Phase.CLOSE), (Phase.DELIVER, Phase.PERCEIVE),
                                          (Phase.WAIT_TAKE, Phase.RETRY), (Phase.RETRY, Phase.PERCEIVE),
                                          (Phase.GO_HOME, Phase.HOLD_HOME)])
def test_a_change_the_table_does_not_hold_is_refused(src, dst):
    from handoverkit.control.handover.state import SpineState

    class _Motion:
        clock_s = phase_t0_s = 0.0
        move = None

    state = SpineState()
    state.phase, state.motion = src, _Motion()  # type: ignore[assignment]
    with pytest.raises(SpineError, match=f"{src.value} -> {dst.value}"):
        state.step(dst)
    assert state.phase is src
