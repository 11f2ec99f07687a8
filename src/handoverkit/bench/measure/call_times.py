"""Wall time of repeated calls, for the scripts that time one model's inference
(`scripts/measure_affordance_speed.py`, `scripts/measure_segmenter_speed.py`)."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

T = TypeVar("T")


def call_times_ms(call: Callable[[T], object], make_input: Callable[[], T], calls: int, *,
                  warmup: int = 2) -> NDArray[np.float64]:
    """Milliseconds of each of `calls` calls of `call` on a fresh `make_input()` (made outside the
    timing), after `warmup` untimed ones."""
    times = []
    for k in range(calls + warmup):
        x = make_input()
        t0 = time.perf_counter()
        call(x)
        if k >= warmup:
            times.append(time.perf_counter() - t0)
    return 1000.0 * np.array(times, dtype=np.float64)


def spread_text(ms: NDArray[np.float64]) -> str:
    """"median M ms, p90 P ms over N calls"."""
    return f"median {np.median(ms):.1f} ms, p90 {np.percentile(ms, 90):.1f} ms over {len(ms)} calls"


__all__ = ["call_times_ms", "spread_text"]
