"""An experiment's report figure: drawn from the results (never re-running episodes), saved beside
report.md as NAME.png; none when there is no outcome. Matplotlib loads only when one is drawn."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from handoverkit.core.outcomes import EpisodeOutcome

Draw = Callable[[Any, Any, list[EpisodeOutcome]], None]  # (figure, axes, outcomes): draws, saves nothing
Figure = Callable[[str, list[EpisodeOutcome], Path], Path | None]  # Experiment.figure


def new_figure(name: str, outcomes: list[EpisodeOutcome], out: Path, *grid: int, **kw: Any):
    """(figure, axes, path) for an experiment's report figure, or None when there is nothing to plot."""
    if not outcomes:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(*grid, **kw)
    return fig, axes, out / f"{name}.png"


def save_figure(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def report_figure(draw: Draw, *grid: int, **kw: Any) -> Figure:
    """An `Experiment.figure` that draws with `draw` on a new figure (`plt.subplots(*grid, **kw)`) and saves it."""
    def figure(name: str, outcomes: list[EpisodeOutcome], out: Path) -> Path | None:
        made = new_figure(name, outcomes, out, *grid, **kw)
        if made is None:
            return None
        fig, axes, path = made
        draw(fig, axes, outcomes)
        return save_figure(fig, path)
    return figure


__all__ = ["Draw", "Figure", "new_figure", "report_figure", "save_figure"]
