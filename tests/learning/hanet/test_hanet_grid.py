"""QuorumGrid: a round returns when every reply is in, at its timeout, or a grace period after its
quorum; everything else is forwarded to the Grid it wraps."""
import time
from types import SimpleNamespace

import pytest

from handoverkit.learning.hanet.federated.grid import QuorumGrid


class _ScriptedGrid:
    """Replies to message i arrive reply_after_s[i] seconds after the push (None: never)."""

    def __init__(self, reply_after_s):
        self.reply_after_s = reply_after_s
        self.run = "the run"

    def push_messages(self, messages):
        self.pushed_at = time.monotonic()
        return [f"m{i}" for i, _ in enumerate(messages)]

    def pull_messages(self, ids):
        now = time.monotonic() - self.pushed_at
        return [SimpleNamespace(metadata=SimpleNamespace(reply_to_message_id=i)) for i in sorted(ids)
                if self.reply_after_s[int(i[1:])] is not None and self.reply_after_s[int(i[1:])] <= now]

    def get_node_ids(self):
        return [1, 2, 3]


def _round(reply_after_s, *, quorum=2, grace_s=0.3, timeout=5.0):
    grid = QuorumGrid(_ScriptedGrid(reply_after_s), quorum=quorum, grace_s=grace_s, poll_s=0.02)  # type: ignore[arg-type]
    t0 = time.monotonic()
    replies = list(grid.send_and_receive([object()] * len(reply_after_s), timeout=timeout))
    return sorted(r.metadata.reply_to_message_id for r in replies), time.monotonic() - t0


def test_a_dead_site_costs_the_grace_not_the_timeout():
    got, took = _round([0.05, 0.1, None])
    assert got == ["m0", "m1"] and 0.35 <= took < 1.0


def test_a_late_reply_within_the_grace_is_kept():
    got, took = _round([0.05, 0.1, 0.25])
    assert got == ["m0", "m1", "m2"] and took < 0.4


def test_without_a_quorum_the_round_ends_at_its_timeout():
    got, took = _round([0.05, None, None], timeout=0.5)
    assert got == ["m0"] and 0.5 <= took < 1.0


def test_everything_else_is_the_wrapped_grids():
    grid = QuorumGrid(_ScriptedGrid([None]), quorum=1, grace_s=1.0)  # type: ignore[arg-type]
    assert grid.run == "the run" and list(grid.get_node_ids()) == [1, 2, 3]


@pytest.mark.parametrize("kwargs", [dict(quorum=0, grace_s=1.0), dict(quorum=1, grace_s=-1.0)])
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(ValueError, match="quorum"):
        QuorumGrid(_ScriptedGrid([]), **kwargs)  # type: ignore[arg-type]
