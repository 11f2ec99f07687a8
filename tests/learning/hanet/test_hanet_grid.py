"""QuorumGrid: a round returns when every reply is in, at its timeout, or a grace period after its
quorum; everything else is forwarded to the Grid it wraps. Time is a fake clock that sleeping
advances, so nothing here depends on the machine's speed."""
from types import SimpleNamespace

import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.federated import grid as grid_module
from handoverkit.learning.hanet.federated.grid import QuorumGrid


class _Clock:
    def __init__(self):
        self.now = 0.0

    def monotonic(self):
        return self.now

    def sleep(self, s):
        self.now += s


@pytest.fixture
def clock(monkeypatch):
    c = _Clock()
    monkeypatch.setattr(grid_module, "time", SimpleNamespace(monotonic=c.monotonic, sleep=c.sleep))
    return c


class _ScriptedGrid:
    """Replies to message i arrive reply_after_s[i] seconds after the push (None: never)."""

    def __init__(self, reply_after_s, clock):
        self.reply_after_s, self.clock = reply_after_s, clock
        self.run = "the run"

    def push_messages(self, messages):
        self.pushed_at = self.clock.now
        return [f"m{i}" for i, _ in enumerate(messages)]

    def pull_messages(self, ids):
        waited = self.clock.now - self.pushed_at
        return [SimpleNamespace(metadata=SimpleNamespace(reply_to_message_id=i)) for i in sorted(ids)
                if self.reply_after_s[int(i[1:])] is not None and self.reply_after_s[int(i[1:])] <= waited]

    def get_node_ids(self):
        return [1, 2, 3]


def _round(clock, reply_after_s, *, quorum=2, grace_s=3.0, timeout=60.0):
    grid = QuorumGrid(_ScriptedGrid(reply_after_s, clock), quorum=quorum, grace_s=grace_s, poll_s=0.5)  # type: ignore[arg-type]
    replies = list(grid.send_and_receive([object()] * len(reply_after_s), timeout=timeout))
    return sorted(r.metadata.reply_to_message_id for r in replies), clock.now


def test_a_dead_site_costs_the_grace_not_the_timeout(clock):
    got, took = _round(clock, [5.0, 8.0, None])
    assert got == ["m0", "m1"] and took == pytest.approx(11.0)


def test_a_late_reply_within_the_grace_is_kept_and_ends_the_round(clock):
    got, took = _round(clock, [5.0, 8.0, 10.0])
    assert got == ["m0", "m1", "m2"] and took == pytest.approx(10.0)


def test_without_a_quorum_the_round_ends_at_its_timeout(clock):
    got, took = _round(clock, [5.0, None, None], timeout=20.0)
    assert got == ["m0"] and took == pytest.approx(20.0)


def test_everything_else_is_the_wrapped_grids(clock):
    grid = QuorumGrid(_ScriptedGrid([None], clock), quorum=1, grace_s=1.0)  # type: ignore[arg-type]
    assert grid.run == "the run" and list(grid.get_node_ids()) == [1, 2, 3]


@pytest.mark.parametrize("kwargs", [dict(quorum=0, grace_s=1.0), dict(quorum=1, grace_s=-1.0)])
def test_bad_settings_are_refused(kwargs, clock):
    with pytest.raises(ConfigError, match="quorum"):
        QuorumGrid(_ScriptedGrid([], clock), **kwargs)  # type: ignore[arg-type]
