"""Rates as reports print them: the count, the share and its 95 % Wilson interval; the success
counts, shares, spreads and status tallies every report's tables and figures take from outcomes.

Wilson's score interval, not the normal approximation: with the few episodes a cell of a benchmark
or an experiment has (n = 2 is common) the normal interval collapses to zero width at 0 % and
100 % and leaves [0, 1]; Wilson's stays inside it and says how little n = 2 shows (1/2: 9-91 %).
"""
from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence

from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus

Z_95 = 1.959964  # the standard normal quantile of a two-sided 95 % interval
NO_VALUE = "-"  # what every table prints where there is no figure (no episode, nothing to time)


def wilson_interval(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of k successes in n trials, as fractions; (0, 1) when n is 0."""
    if n <= 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def rate_cell(k: int, n: int) -> str:
    """'45 % (9/20)', or '-' without episodes."""
    return NO_VALUE if n <= 0 else f"{100 * k / n:.0f} % ({k}/{n})"


def count_cell(k: int, n: int, digits: int = 0) -> str:
    """'9/20 (45 %)' (the share with `digits` decimals), or '-' without episodes: the experiments' reports."""
    return NO_VALUE if n <= 0 else f"{k}/{n} ({100 * k / n:.{digits}f} %)"


def interval_cell(k: int, n: int) -> str:
    """The 95 % Wilson interval in percent, '26-66 %', or '-' without episodes."""
    if n <= 0:
        return NO_VALUE
    lo, hi = wilson_interval(k, n)
    return f"{100 * lo:.0f}-{100 * hi:.0f} %"


def number_cell(value: float | None, digits: int) -> str:
    """A figure with `digits` decimals, or '-' where there is none (None or NaN)."""
    return NO_VALUE if value is None or math.isnan(value) else f"{value:.{digits}f}"


def successes(outcomes: Iterable[EpisodeOutcome]) -> int:
    """How many of the outcomes are successes."""
    return sum(o.status is EpisodeStatus.SUCCESS for o in outcomes)


def success_cell(outcomes: Sequence[EpisodeOutcome]) -> str:
    """'9/20 (45 %)' of the outcomes' successes, or '-' without outcomes."""
    return count_cell(successes(outcomes), len(outcomes))


def success_pct(outcomes: Sequence[EpisodeOutcome]) -> float:
    """The successes' share in percent, 0 without outcomes (a figure's bar)."""
    return 100 * successes(outcomes) / max(len(outcomes), 1)


def spread_cell(values: Sequence[float], digits: int = 2) -> str:
    """'19.42 +- 1.03': the mean and the standard deviation, or '-' without values."""
    if not values:
        return NO_VALUE
    import numpy as np

    return f"{np.mean(values):.{digits}f} +- {np.std(values):.{digits}f}"


def statuses_cell(outcomes: Iterable[EpisodeOutcome]) -> str:
    """'grasp_failure 2, success 7': how many outcomes ended in each status, by status name."""
    counts = Counter(o.status.value for o in outcomes)
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))


__all__ = ["NO_VALUE", "Z_95", "count_cell", "interval_cell", "number_cell", "rate_cell", "spread_cell",
           "statuses_cell", "success_cell", "success_pct", "successes", "wilson_interval"]
