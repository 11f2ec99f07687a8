"""Summaries of episode results: tables and a figure, from the JSON lines alone (no re-runs).

Every row is of one family (parallel-jaw, soft, dexterous, robot-to-human: different tasks): when
the results hold several, the family is a column and each gets its own ALL row. Success prints
with its count and 95 % Wilson interval (bench/rates.py); no value prints as "-"."""
from __future__ import annotations

import os
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from handoverkit.bench.rates import NO_VALUE, interval_cell, rate_cell, wilson_interval
from handoverkit.core.errors import ConfigError, ResultsError, UnknownNameError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus

STATUS_ORDER = [s.value for s in EpisodeStatus]
KEYS = ("setup", "scene", "policy", "family", "object", "hold", "arm", "effector")


def family(o: EpisodeOutcome) -> str:
    """The episode's family: stamped by the benchmark, else its policy's (a policy not registered here: "-")."""
    if o.metrics.get("family"):
        return str(o.metrics["family"])
    from handoverkit.bench.experiments.estimate import family_of

    try:
        return family_of(o.policy)
    except UnknownNameError:
        return NO_VALUE


def _value(o: EpisodeOutcome, key: str) -> str:
    if key == "family":
        return family(o)
    if key == "setup":  # the scene's name with what was swapped (`pinch-banana+lime`), from the episode id
        return o.episode_id.split("/")[0]
    if key in ("scene", "policy"):
        return str(getattr(o, key))
    return str(o.metrics.get(key))


def summarize(outcomes: list[EpisodeOutcome], key: str = "setup") -> list[dict]:
    """One row per group: counts of each status, timings and the commonest failure reason. `key`
    is one of KEYS or several joined by commas (`object,policy`)."""
    keys = key.split(",")
    groups: dict[tuple[str, str], list[EpisodeOutcome]] = defaultdict(list)
    for o in outcomes:  # grouped by family as well, whatever the key: families are never pooled
        groups[(family(o), " / ".join(_value(o, k) for k in keys))].append(o)
    rows = []
    for (fam, name), items in sorted(groups.items()):
        counts = Counter(o.status.value for o in items)
        lo, hi = wilson_interval(counts["success"], len(items))
        rows.append({
            key: name, "family": fam, "episodes": len(items), "success_rate": counts["success"] / len(items),
            "success_ci95": (lo, hi),
            **{s: counts.get(s, 0) for s in STATUS_ORDER},
            "median_total_s": float(np.median([o.timings.total_s for o in items])),
            "median_sim_s": float(np.median([o.timings.sim_time_s for o in items])),
            "max_human_force_n": float(max(o.max_human_force_n for o in items)),
            "reasons": _reasons(items),
        })
    return rows


def _reasons(items: list[EpisodeOutcome]) -> str:
    """The commonest failure reason and how often it occurred, e.g. '4x the hand closed but ...'."""
    reasons = Counter(o.reason for o in items if o.status is not EpisodeStatus.SUCCESS and o.reason)
    if not reasons:
        return ""
    reason, n = reasons.most_common(1)[0]
    more = f" (+{len(reasons) - 1} other)" if len(reasons) > 1 else ""
    return f"{n}x {reason[:70]}{more}"


def _cells(rows: list[dict], key: str, reasons: bool = False) -> tuple[list[str], list[list[str]]]:
    used = [s for s in STATUS_ORDER if s != "success" and any(r[s] for r in rows)]
    families = sorted({r["family"] for r in rows})
    by_family = len(families) > 1 and "family" not in key.split(",")  # a column only where it tells rows apart
    head = [key.replace(",", " / "), *(["family"] * by_family), "n", "success", "95 % CI", *used, "max F human (N)",
            "median wall (s)", *(["commonest failure reason"] * reasons)]
    body = []
    for fam in families:  # each family's rows, then its ALL row: never one over two families
        mine = [r for r in rows if r["family"] == fam]
        body += [[r[key], *([fam] * by_family), str(r["episodes"]), rate_cell(r["success"], r["episodes"]),
                  interval_cell(r["success"], r["episodes"]), *(str(r[s]) for s in used),
                  f"{r['max_human_force_n']:.0f}", f"{r['median_total_s']:.1f}", *([r["reasons"] or NO_VALUE] * reasons)]
                 for r in mine]
        if len(mine) > 1:
            total, succ = sum(r["episodes"] for r in mine), sum(r["success"] for r in mine)
            body.append(["ALL", *([fam] * by_family), str(total), rate_cell(succ, total), interval_cell(succ, total),
                         *(str(sum(r[s] for r in mine)) for s in used), f"{max(r['max_human_force_n'] for r in mine):.0f}",
                         NO_VALUE, *([NO_VALUE] * reasons)])
    return head, body


def format_table(rows: list[dict], key: str = "setup", reasons: bool = False) -> str:
    if not rows:
        return "(no episodes)"
    head, body = _cells(rows, key, reasons)
    widths = [max(len(x) for x in col) for col in zip(head, *body)]

    def line(cells: list[str]) -> str:
        return "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()

    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, body)])


def format_markdown(rows: list[dict], key: str = "setup") -> str:
    if not rows:
        return "(no episodes)"
    head, body = _cells(rows, key)
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(out + ["| " + " | ".join(r) + " |" for r in body])


def plot_outcomes(rows: list[dict], path: Path, key: str = "setup", title: str = "Episode outcomes") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not rows:
        raise ResultsError(f"no episodes to plot in {path}")
    fmt = path.suffix.lower().lstrip(".")
    accepted = plt.figure().canvas.get_supported_filetypes()
    plt.close("all")
    if fmt not in accepted:
        raise ConfigError(f"figure {path}: format {fmt or '(none)'!r} is not supported; accepted: {', '.join(sorted(accepted))}")
    if path.is_dir():
        raise ConfigError(f"figure {path} is a folder; name a file such as {path / 'outcomes.png'}")
    several = len({r["family"] for r in rows}) > 1
    names = [f"{r[key]}\n{r['family']}" if several else r[key] for r in rows]  # one object in two families: two bars
    fig, ax = plt.subplots(figsize=(max(6, 0.55 * len(names) + 2), 4))
    bottom = np.zeros(len(rows))
    colors = {"success": "#2e7d32", "human_contact": "#c62828", "object_drop": "#ef6c00", "timeout": "#6d4c41",
              "grasp_failure": "#f9a825", "planning_failure": "#5e35b1", "perception_failure": "#1565c0",
              "wrong_orientation": "#00838f"}
    for s in STATUS_ORDER:
        vals = np.array([r[s] / r["episodes"] for r in rows])
        if vals.any():
            ax.bar(names, vals, bottom=bottom, label=s.replace("_", " "), color=colors[s])
            bottom += vals
    # each bar's count and its success rate's 95 % Wilson interval: n = 2 must not read like n = 200
    x = np.arange(len(rows))
    share = np.array([r["success_rate"] for r in rows])
    lo, hi = (np.array([r["success_ci95"][k] for r in rows]) for k in (0, 1))
    ax.errorbar(x, share, yerr=[share - lo, hi - share], fmt="none", ecolor="black", capsize=3, lw=1,
                label="success, 95 % interval")
    for k, r in enumerate(rows):
        ax.text(k, 1.01, f"n={r['episodes']}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x, names)
    ax.set_ylabel("fraction of episodes")
    ax.set_ylim(0, 1.1)
    ax.set_title(title)
    ax.legend(fontsize=7, loc="lower right")
    plt.setp(ax.get_xticklabels(), rotation=45, ha="right", fontsize=8)
    fig.tight_layout()
    # Through a temporary file renamed over the target: a failed write leaves what was there.
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    except OSError as exc:
        raise ConfigError(f"cannot write the figure {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
        tmp.unlink(missing_ok=True)
