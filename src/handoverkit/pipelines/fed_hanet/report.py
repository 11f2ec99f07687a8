"""The Fed-HANet seed's "no finger pinched" (001, Sec. V), per episode, from the judge's outcome."""
from __future__ import annotations

from typing import Any

from handoverkit.core.outcomes import EpisodeOutcome

# A jaw squeezing a finger presses with the grip force (tens of N); a brush by the slowly moving
# hand stays well under this. Our threshold: the seed reports only that no finger was pinched.
PINCH_FORCE_N = 10.0


def finger_pinch_report(outcome: EpisodeOutcome, pinch_force_n: float = PINCH_FORCE_N) -> dict[str, Any]:
    """The seed's "no finger pinched", per episode, from the judge's peak contact force on the giver."""
    return {"max_human_force_n": round(float(outcome.max_human_force_n), 2), "pinch_force_n": pinch_force_n,
            "no_finger_pinched": bool(outcome.max_human_force_n < pinch_force_n)}


__all__ = ["PINCH_FORCE_N", "finger_pinch_report"]
