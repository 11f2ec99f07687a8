"""The one batch runner: independent jobs run serially or in worker processes, each result handed
back (and so recorded) as soon as it ends, a dead worker reported instead of waited for.

Every command and script that runs many episodes goes through `run_batch`, so that a killed or
out-of-memory worker never hangs a run and finished results are always on disk.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from handoverkit.core.errors import HandoverkitError

J = TypeVar("J")
R = TypeVar("R")


class WorkerDied(HandoverkitError):
    """A worker process died (out of memory, killed) before its job ended."""


def run_batch(fn: Callable[..., R], jobs: Iterable[J], *, workers: int = 1, desc: str = "",
              kwargs: dict[str, Any] | None = None, progress: bool = True) -> Iterator[R]:
    """Yield `fn(job, **kwargs)` for every job, in the order they finish. `fn` and the jobs must
    pickle when `workers > 1` (a module-level function). Raises WorkerDied naming what to rerun."""
    from tqdm import tqdm

    if workers < 1:
        raise HandoverkitError(f"workers (--jobs) must be at least 1, got {workers}")
    jobs = list(jobs)
    kwargs = kwargs or {}
    bar = tqdm(total=len(jobs), desc=desc, unit="episode", disable=not progress)
    if workers == 1:
        try:
            for job in jobs:
                yield fn(job, **kwargs)
                bar.update()
        finally:
            bar.close()
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool
    from multiprocessing import get_context

    # An executor, not multiprocessing.Pool: when a worker dies the Pool waits forever for its
    # job, the executor raises BrokenProcessPool. Spawned workers: MuJoCo's renderers and
    # MediaPipe's threads do not survive a fork.
    from handoverkit.plugins import load_plugins, loaded_plugins

    # Spawned workers start with the built-in registries: they load the same user plugins first.
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=load_plugins,
                               initargs=(list(loaded_plugins()),))
    try:
        for future in as_completed([pool.submit(fn, job, **kwargs) for job in jobs]):
            yield future.result()
            bar.update()
    except BrokenProcessPool:
        raise WorkerDied("a worker process died (out of memory or killed); the results that ended are kept: "
                         "run the same command again (with --resume where it has one) to go on from there") from None
    finally:
        bar.close()
        pool.shutdown(wait=False, cancel_futures=True)


def note(text: str) -> None:
    """A line printed above the progress bar."""
    from tqdm import tqdm

    tqdm.write(text)


__all__ = ["WorkerDied", "note", "run_batch"]
