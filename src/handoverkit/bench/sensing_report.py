"""How well the spine's sensing agrees with the simulator's truth, from results files only.

Every episode's outcome carries `metrics["sensing"]` (bench/judges/sensing.py): per-period agreement of
the hold belief, and the release decision (right or wrong, and how late). This module pools them
by policy and hold and prints one table; it never re-runs episodes.
"""
from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

import numpy as np

from handoverkit.bench.rates import count_cell
from handoverkit.core.outcomes import EpisodeOutcome


def _ms(values: list[float]) -> str:
    if not values:
        return "-"
    v = np.asarray(values) * 1000
    return f"{np.median(v):.0f} / {np.percentile(v, 95):.0f} / {v.max():.0f}"


def sensing_table(outcomes: Iterable[EpisodeOutcome]) -> str:
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for o in outcomes:
        s = o.metrics.get("sensing")
        if s:
            groups[(o.policy, o.metrics.get("hold") or "-")].append(s)
    rows = ["| policy | hold | episodes | with a hold belief | hold agreement (periods) | hold latency ms "
            "(median / p95 / max) | release decisions right | release latency ms (median / p95 / max) |",
            "|---|---|---|---|---|---|---|---|"]
    total: defaultdict[str, list[dict]] = defaultdict(list)
    for (policy, hold), items in sorted(groups.items()):
        rows.append(_row(policy, hold, items))
        total["all"] += items
    if len(groups) > 1:
        rows.append(_row("**all**", "", total["all"]))
    return "\n".join(rows)


def _row(policy: str, hold: str, items: list[dict]) -> str:
    believed = [s for s in items if s["hold_periods"]]
    agree = sum(s["hold_agree"] for s in believed)
    periods = sum(s["hold_periods"] for s in believed)
    decisions = [s for s in items if s.get("release_decision_correct") is not None]
    right = sum(bool(s["release_decision_correct"]) for s in decisions)
    hold_lat = [s["hold_latency_s"] for s in believed if s.get("hold_latency_s") is not None]
    rel_lat = [s["release_latency_s"] for s in decisions if s.get("release_latency_s") is not None]
    return (f"| {policy} | {hold} | {len(items)} | {len(believed)} | {count_cell(agree, periods, 1)} | {_ms(hold_lat)} | "
            f"{count_cell(right, len(decisions), 1)} | {_ms(rel_lat)} |")


__all__ = ["sensing_table"]
