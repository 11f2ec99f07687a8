"""What a policy says about itself while it runs; the episode runner reads it every period."""
from __future__ import annotations

from dataclasses import dataclass, field

from handoverkit.core.outcomes import EpisodeStatus


@dataclass
class PolicyReport:
    """What a policy says about itself while it runs; the episode runner reads it every period."""

    failure: EpisodeStatus | None = None
    reason: str = ""
    finished: bool = False  # the object is delivered and held still
    perception_s: float = 0.0
    planning_s: float = 0.0
    phase: str = "start"
    events: list[tuple[float, str]] = field(default_factory=list)

    def enter(self, t_s: float, phase: str) -> None:
        self.phase = phase
        self.events.append((round(t_s, 4), phase))

    def fail(self, status: EpisodeStatus, reason: str) -> None:
        if self.failure is None:
            self.failure, self.reason = status, reason
