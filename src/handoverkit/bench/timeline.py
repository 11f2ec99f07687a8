"""The demo's timeline: the phases on a strip of their own, the force on the person against its
limit, and the robot's own forces (grip, wrist) on a panel without that limit.

The contact-force limit of a scene bounds the force on a PERSON; drawn over the wrist force, a
wrist load of 230 N (the receiver pulling the object out of the hand) read as a violation of it.
So each signal sits on the panel of what bounds it."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from handoverkit.core.outcomes import EpisodeOutcome

MERGE_S = 0.2  # events closer than this share one label
HUMAN_COLOUR, GRIP_COLOUR, WRIST_COLOUR, PHASE_COLOUR = "#c62828", "#2e7d32", "#555555", "#1565c0"


def merged_events(events: Sequence[tuple[float, str]], within_s: float = MERGE_S) -> list[tuple[float, list[str]]]:
    """Events closer than `within_s` to the first of a group, as (time of the group, names)."""
    merged: list[tuple[float, list[str]]] = []
    for t, name in events:
        if merged and t - merged[-1][0] < within_s:
            merged[-1][1].append(name)
        else:
            merged.append((float(t), [str(name)]))
    return merged


def plot_timeline(path: Path, times_s: Sequence[float], human_force_n: Sequence[float], grip_force_n: Sequence[float],
                  wrist_force_n: Sequence[float], outcome: EpisodeOutcome, limit_n: float) -> None:
    import matplotlib.pyplot as plt

    fig = timeline_figure(times_s, human_force_n, grip_force_n, wrist_force_n, outcome, limit_n)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def timeline_figure(times_s: Sequence[float], human_force_n: Sequence[float], grip_force_n: Sequence[float],
                    wrist_force_n: Sequence[float], outcome: EpisodeOutcome, limit_n: float) -> Any:
    """Three panels over simulated time: the phases (every label whole, inside the figure), the
    contact force on the human with `limit_n` (its axis always reaches the limit, so that 0 N
    reads as far from it), and the grip and untared wrist forces (no limit of their own)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = merged_events(outcome.events)
    labels = [" / ".join(names) for _, names in groups]
    longest = max((len(text) for text in labels), default=10)
    # The phase strip is as tall as its longest label set upright (about 0.055 in a character at 7 pt) and the title.
    strip_in = min(4.5, 0.6 + 0.055 * longest)
    fig, (ax_ph, ax_h, ax_r) = plt.subplots(3, 1, sharex=True, figsize=(11, strip_in + 4.8),
                                           gridspec_kw={"height_ratios": [strip_in, 2.0, 2.2]}, layout="constrained")
    for ax in (ax_ph, ax_h, ax_r):
        for t, _ in groups:
            ax.axvline(t, color="#999", lw=0.6, zorder=0)
    ax_ph.set_ylim(0, 1)
    ax_ph.set_yticks([])
    for side in ("left", "right", "top"):
        ax_ph.spines[side].set_visible(False)
    for (t, _), text in zip(groups, labels):
        ax_ph.text(t, 0.02, " " + text, rotation=90, va="bottom", ha="center", fontsize=7, color=PHASE_COLOUR)
    ax_ph.set_title(f"{outcome.scene}: {outcome.status.value}  (phases and events, simulated s)", fontsize=10)

    peak_h = max([0.0, *human_force_n])
    ax_h.plot(times_s, human_force_n, color=HUMAN_COLOUR, label=f"contact force on the human (peak {peak_h:.1f} N)")
    ax_h.axhline(limit_n, ls="--", color=HUMAN_COLOUR, lw=0.9, label=f"limit on the human {limit_n:.0f} N")
    ax_h.set_ylim(0, 1.15 * max(limit_n, peak_h, 1.0))
    ax_h.set_ylabel("on the human (N)")

    ax_r.plot(times_s, grip_force_n, color=GRIP_COLOUR, label="grip force on the object")
    ax_r.plot(times_s, wrist_force_n, color=WRIST_COLOUR, lw=0.8, label="wrist F/T |force| (untared)")
    # Scaled to the data, so that forces of a few newtons are not flattened.
    ax_r.set_ylim(0, 1.15 * max([1.0, *grip_force_n, *wrist_force_n]))
    ax_r.set_ylabel("robot side (N)")
    ax_r.set_xlabel("simulated time (s)")
    # Legends beside the panels, never over a curve or a label.
    for ax in (ax_h, ax_r):
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0.0)
    return fig


__all__ = ["merged_events", "plot_timeline", "timeline_figure"]
