"""A giver's recorded motion: where a person's hand was, over time, relative to where it held the
object out (`handoverkit giver from-video` writes it; the simulated giver follows it).

Positions are in the **giver's frame**, which does not depend on where the giver stands:
`forward` points from the person to the receiver (the robot), `left` to the person's left, `up`
against gravity. An offset of zero is the hold: the simulated giver offers the object at its scene's
offer point there, so one recording serves a frontal and a lateral giver alike.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.jsonfile import read_format_json

GIVER_MOTION_FORMAT = "handoverkit-giver-motion/1"
MAX_OFFSET_M = 0.6  # a recorded hand further than this from its hold is not an offer the scene can hold


@dataclass(frozen=True, kw_only=True)
class GiverMotion:
    """Hand positions over time (the first sample at 0 s), and when the offer's phases began."""

    times_s: tuple[float, ...]
    offsets_m: tuple[tuple[float, float, float], ...]  # (forward, left, up) from the hold position
    approach_start_s: float  # the hand starts towards the receiver
    hold_start_s: float  # the hand has come to rest, holding the object out
    source: str = ""  # the video it came from, for the report

    def __post_init__(self) -> None:
        t = np.asarray(self.times_s, dtype=float)
        p = np.asarray(self.offsets_m, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ConfigError(f"a giver motion needs at least 2 samples, got {t.size}")
        if p.shape != (t.size, 3):
            raise ConfigError(f"a giver motion needs one (forward, left, up) offset per time: {t.size} times, "
                              f"offsets of shape {p.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ConfigError("a giver motion's times and offsets must be finite numbers (no NaN)")
        if abs(t[0]) > 1e-9 or np.any(np.diff(t) <= 0):
            raise ConfigError("a giver motion's times must start at 0 s and increase")
        far = float(np.linalg.norm(p, axis=1).max())
        if far > MAX_OFFSET_M:
            raise ConfigError(f"a giver motion moves the hand {far:.2f} m from its hold; at most {MAX_OFFSET_M} m "
                              "(record a shorter approach, or `giver from-video --max-travel-m`)")
        if not 0.0 <= self.approach_start_s <= self.hold_start_s <= t[-1]:
            raise ConfigError(f"a giver motion needs 0 <= approach_start_s ({self.approach_start_s}) <= hold_start_s "
                              f"({self.hold_start_s}) <= its duration ({t[-1]:.3f} s)")
        object.__setattr__(self, "times_s", tuple(float(v) for v in t))
        object.__setattr__(self, "offsets_m", tuple((float(a), float(b), float(c)) for a, b, c in p))

    @property
    def duration_s(self) -> float:
        return self.times_s[-1]

    def offset_m(self, t_s: float) -> NDArray[np.float64]:
        """(forward, left, up) at `t_s`, linearly between samples; the last sample after the end."""
        p = np.asarray(self.offsets_m)
        return np.array([np.interp(t_s, self.times_s, p[:, k]) for k in range(3)])

    def to_json(self) -> dict[str, Any]:
        return {"format": GIVER_MOTION_FORMAT, "source": self.source, "approach_start_s": self.approach_start_s,
                "hold_start_s": self.hold_start_s, "frame": "giver: forward (to the receiver), left, up; metres",
                "times_s": [round(v, 4) for v in self.times_s],
                "offsets_m": [[round(v, 5) for v in p] for p in self.offsets_m]}


def save_giver_motion(motion: GiverMotion, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(motion.to_json(), indent=1) + "\n")
    return path


def load_giver_motion(path: Path | str) -> GiverMotion:
    """A giver motion file; ConfigError naming the file and the problem otherwise."""
    path = Path(path)
    data = read_format_json(path, GIVER_MOTION_FORMAT, ConfigError, what="giver motion file")
    try:
        return GiverMotion(times_s=tuple(data["times_s"]), offsets_m=tuple(tuple(p) for p in data["offsets_m"]),
                           approach_start_s=float(data["approach_start_s"]), hold_start_s=float(data["hold_start_s"]),
                           source=str(data.get("source", "")))
    except KeyError as exc:
        raise ConfigError(f"{path}: a giver motion file needs {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{path}: {exc}") from None


def giver_axes_world(facing_rad: float) -> NDArray[np.float64]:
    """Columns: the giver's forward, left and up in the world, for a giver facing `facing_rad`
    (the heading of `forward` about the world's z)."""
    f = np.array([math.cos(facing_rad), math.sin(facing_rad), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    return np.column_stack([f, np.cross(up, f), up])


__all__ = ["GIVER_MOTION_FORMAT", "GiverMotion", "giver_axes_world", "load_giver_motion", "save_giver_motion"]
