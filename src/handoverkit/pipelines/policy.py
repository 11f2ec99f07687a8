"""What a policy is to the episode runner: a step-wise controller that may give up with a reason.

Pipelines implement it; the bench drives it. It lives here, above bench, so that pipelines need
nothing from the bench layer."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.sim.world import SimWorld


@dataclass
class PolicyReport:
    """What a policy says about itself while it runs; the runner reads it every step."""

    failure: EpisodeStatus | None = None
    reason: str = ""
    finished: bool = False  # the policy has delivered the object and is holding still
    perception_s: float = 0.0
    planning_s: float = 0.0
    phase: str = "start"
    events: list[tuple[float, str]] = field(default_factory=list)

    def enter(self, t_s: float, phase: str) -> None:
        self.phase = phase
        self.events.append((round(t_s, 4), phase))

    def fail(self, status: EpisodeStatus, reason: str) -> None:
        self.failure, self.reason = status, reason


class Policy(Protocol):
    name: str
    report: PolicyReport

    def reset(self, world: SimWorld) -> None: ...

    def act(self, world: SimWorld) -> None:
        """Set the actuator commands for the next physics step."""

    def stop(self, world: SimWorld) -> None:
        """Hold still now (a safety stop): no further motion."""

    def close(self) -> None:
        """Free what the policy holds (detectors, models); the runner calls it once, at the end."""


def require_effector(world_or_effector, policy: str, kind) -> None:
    """A policy built for one kind of hand refuses a scene (or an effector model) with another."""
    from handoverkit.core.errors import ConfigError

    have = getattr(getattr(world_or_effector, "scene", None), "effector", world_or_effector)
    if kind is not None and have.kind is not kind:
        raise ConfigError(f"policy {policy!r} needs a {kind.value.replace('_', '-')} end-effector; the scene has "
                          f"{have.name!r} (swap it with --effector)")
