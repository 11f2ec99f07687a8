"""The benchmark's leaderboard: per pipeline and family the success and failure rates (each with
its count; success with its 95 % Wilson interval), times and forces, as a markdown table, a CSV
file and a figure, from a results file alone. A pipeline run on two families' scenes gets a row
per family: their rates are of different tasks and are never pooled. No figure prints as "-".

Beside it, labelled as other benchmarks' figures and not comparable one to one (other robots,
objects, hands and protocols): HandoverSim's s0 setup, sequential, Christen et al. 2023 75.23 %
success in 7.92 s; GenH2R 86.57 %.
"""
from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from handoverkit.bench.rates import interval_cell, number_cell, rate_cell, successes, wilson_interval
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus

STATUSES = tuple(EpisodeStatus)
ANCHORS = ("HandoverSim s0 (sequential), Christen et al. 2023: 75.23 % success, 7.92 s",
           "GenH2R on HandoverSim s0: 86.57 % success")
COLUMNS = ("pipeline", "family", "episodes", "successes", "success_ci95_low", "success_ci95_high",
           *(s.value for s in STATUSES), "time_to_handover_s", "total_sim_s", "max_human_force_n", "perception_wall_s",
           "planning_wall_s")


def time_to_handover_s(o: EpisodeOutcome) -> float | None:
    """Simulated seconds until the hand-over: the giver let go with the robot holding the object
    (human-to-robot), or the receiver took it (robot-to-human)."""
    r2h = o.metrics.get("r2h") or {}
    if r2h.get("time_to_handover_s") is not None:
        return float(r2h["time_to_handover_s"])
    return None if o.release_time_s is None or o.status is not EpisodeStatus.SUCCESS else float(o.release_time_s)


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def rows(outcomes: list[EpisodeOutcome]) -> list[dict[str, object]]:
    by: defaultdict[tuple[str, str], list[EpisodeOutcome]] = defaultdict(list)
    for o in outcomes:
        by[(o.policy, str(o.metrics.get("family") or "-"))].append(o)
    table = []
    for (policy, family), sel in by.items():
        n = len(sel)
        wins = successes(sel)
        lo, hi = wilson_interval(wins, n)
        row: dict[str, object] = {"pipeline": policy, "family": family, "episodes": n, "successes": wins,
                                  "success_ci95_low": lo, "success_ci95_high": hi}
        for s in STATUSES:
            row[s.value] = sum(o.status is s for o in sel) / n
        row["time_to_handover_s"] = _mean([t for t in map(time_to_handover_s, sel) if t is not None])
        row["total_sim_s"] = _mean([o.timings.sim_time_s for o in sel])
        row["max_human_force_n"] = max(o.max_human_force_n for o in sel)
        row["perception_wall_s"] = _mean([o.timings.perception_s for o in sel])
        row["planning_wall_s"] = _mean([o.timings.planning_s for o in sel])
        table.append(row)
    return sorted(table, key=lambda r: (-float(r["success"]), str(r["pipeline"]), str(r["family"])))  # type: ignore[arg-type]


def _number(value: object, digits: int) -> str:
    """A figure with `digits` decimals, or "-" where there is none (no handover to time)."""
    return number_cell(float(value), digits)  # type: ignore[arg-type]


def markdown(table: list[dict[str, object]]) -> list[str]:
    head = ["pipeline", "family", "episodes", "success", "success 95 % CI", "human contact", "drop", "timeout", "grasp f.",
            "planning f.", "perception f.", "wrong orient.", "to handover (s)", "total (s, sim)", "max force (N)",
            "perception (s, wall)", "planning (s, wall)"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for r in table:
        n = int(r["episodes"])  # type: ignore[call-overload]
        cells = [str(r["pipeline"]), str(r["family"]), str(n), rate_cell(int(r["successes"]), n),  # type: ignore[call-overload]
                 interval_cell(int(r["successes"]), n)]  # type: ignore[call-overload]
        # each failure's share with its count: "50 % (1)"
        cells += [f"{100 * float(r[s.value]):.0f} % ({round(float(r[s.value]) * n)})"  # type: ignore[arg-type]
                  for s in STATUSES if s is not EpisodeStatus.SUCCESS]
        cells += [_number(r[k], 2) for k in ("time_to_handover_s", "total_sim_s")]
        cells += [_number(r["max_human_force_n"], 1)]
        cells += [_number(r[k], 2) for k in ("perception_wall_s", "planning_wall_s")]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Other benchmarks' figures, for orientation only (other robots, objects and protocols; not comparable "
              "one to one):", "", *(f"- {a}" for a in ANCHORS)]
    return lines


def write_csv(table: list[dict[str, object]], path: Path) -> Path:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in table:
            # no figure (NaN) is an empty cell, which CSV readers take as missing
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else round(v, 4) if isinstance(v, float) else v)
                        for k, v in r.items()})
    return path


def figure(table: list[dict[str, object]], path: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not table:
        return None
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(table)), 3.6))
    bottom = np.zeros(len(table))
    for s in STATUSES:
        share = np.array([100 * float(r[s.value]) for r in table])  # type: ignore[arg-type]
        if share.any():
            ax.bar(range(len(table)), share, bottom=bottom, label=s.value.replace("_", " "))
            bottom += share
    # each bar's count and its success rate's 95 % interval: a bar of n = 2 must not read like one of 200
    x = np.arange(len(table))
    share = np.array([100 * float(r["success"]) for r in table])  # type: ignore[arg-type]
    lo = np.array([100 * float(r["success_ci95_low"]) for r in table])  # type: ignore[arg-type]
    hi = np.array([100 * float(r["success_ci95_high"]) for r in table])  # type: ignore[arg-type]
    ax.errorbar(x, share, yerr=[share - lo, hi - share], fmt="none", ecolor="black", capsize=3, lw=1,
                label="success, 95 % interval")
    for k, r in enumerate(table):
        ax.text(k, 101, f"n={r['episodes']}", ha="center", va="bottom", fontsize=6)
    ax.set_xticks(range(len(table)), [f"{r['pipeline']}\n{r['family']}" for r in table], rotation=30, ha="right",
                  fontsize=7)
    ax.set_ylabel("% of episodes")
    ax.set_ylim(0, 108)
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_leaderboard(outcomes: list[EpisodeOutcome], out: Path, title: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    table = rows(outcomes)
    write_csv(table, out / "leaderboard.csv")
    fig = figure(table, out / "leaderboard.png")
    lines = [f"# {title}", "", f"{len(outcomes)} episodes.", "", *markdown(table), ""]
    if fig is not None:
        lines += [f"![statuses per pipeline]({fig.name})", ""]
    report = out / "leaderboard.md"
    report.write_text("\n".join(lines))
    return report


__all__ = ["ANCHORS", "rows", "time_to_handover_s", "write_leaderboard"]
