"""A Flower Grid whose rounds end a grace period after their quorum, instead of at the round's
timeout: a site whose ClientApp died mid-round leaves no reply, and waiting for it costs the whole
timeout (an hour by default) in every round it misses."""
from __future__ import annotations

import time
from collections.abc import Iterable

from flwr.common import Message, RecordDict
from flwr.common.typing import Run
from flwr.serverapp import Grid

from handoverkit.core.errors import ConfigError

__all__ = ["QuorumGrid"]


class QuorumGrid(Grid):
    """Forwards to `inner`; `send_and_receive` returns once every reply is in, at `timeout`, or
    `grace_s` after `quorum` replies are in, whichever comes first."""

    def __init__(self, inner: Grid, *, quorum: int, grace_s: float, poll_s: float = 0.5) -> None:
        if quorum < 1 or grace_s < 0 or poll_s <= 0:
            raise ConfigError(f"quorum {quorum} must be >= 1, grace_s {grace_s} >= 0 and poll_s {poll_s} > 0")
        self._inner, self._quorum, self._grace_s, self._poll_s = inner, quorum, grace_s, poll_s

    def set_run(self, run_id: int) -> None:
        self._inner.set_run(run_id)

    @property
    def run(self) -> Run:
        return self._inner.run

    def create_message(self, content: RecordDict, message_type: str, dst_node_id: int, group_id: str,
                       ttl: float | None = None) -> Message:
        return self._inner.create_message(content, message_type, dst_node_id, group_id, ttl)

    def get_node_ids(self) -> Iterable[int]:
        return self._inner.get_node_ids()

    def push_messages(self, messages: Iterable[Message]) -> Iterable[str]:
        return self._inner.push_messages(messages)

    def pull_messages(self, message_ids: Iterable[str]) -> Iterable[Message]:
        return self._inner.pull_messages(message_ids)

    def send_and_receive(self, messages: Iterable[Message], *, timeout: float | None = None) -> Iterable[Message]:
        pending = set(self.push_messages(messages))
        start = time.monotonic()
        replies: list[Message] = []
        quorum_at: float | None = None
        while pending:
            got = list(self.pull_messages(pending))
            replies.extend(got)
            pending.difference_update(m.metadata.reply_to_message_id for m in got)
            now = time.monotonic()
            if quorum_at is None and len(replies) >= self._quorum:
                quorum_at = now
            if not pending or (timeout is not None and now - start >= timeout) or (
                    quorum_at is not None and now - quorum_at >= self._grace_s):
                break
            time.sleep(self._poll_s)
        return replies
