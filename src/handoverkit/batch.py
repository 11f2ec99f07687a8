"""The one batch runner: independent jobs run serially, in worker processes or on Ray, each result
handed back (and so recorded) as soon as it ends, a dead worker reported instead of waited for.

Every command and script that runs many episodes goes through `run_batch`, so that a killed or
out-of-memory worker never hangs a run and finished results are always on disk. It sits beside
plugins.py, outside the layers, because learning (data generation) and bench (episodes) both run
their jobs through it and learning may not import bench.

Two back ends, one contract: `local` (the default) runs the jobs in spawned processes on this
machine; `ray` runs them as Ray tasks, on a local Ray started for the call (`workers` CPUs) or on
a running cluster (`address="HOST:PORT"`, every CPU the cluster has). Either way the results are
yielded as they finish, an exception raised in a job is raised again as itself, and a worker that
dies raises `WorkerDied` (with Ray, once the other jobs have ended and been yielded).
"""
from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from handoverkit.core.errors import HandoverkitError

J = TypeVar("J")
R = TypeVar("R")

BACKENDS = ("local", "ray")
RAY_EXTRA = "pip install 'handoverkit[ray]'"
_DIED = ("a worker process died (out of memory or killed); the results that ended are kept: "
         "run the same command again (with --resume where it has one) to go on from there")


class WorkerDied(HandoverkitError):
    """A worker process died (out of memory, killed) before its job ended."""


def run_batch(fn: Callable[..., R], jobs: Iterable[J], *, workers: int = 1, desc: str = "",
              kwargs: dict[str, Any] | None = None, progress: bool = True, backend: str = "local",
              address: str | None = None, unit: str = "episode") -> Iterator[R]:
    """Yield `fn(job, **kwargs)` for every job, in the order they finish. `fn` and the jobs must
    pickle when `workers > 1` or on Ray (a module-level function). Raises WorkerDied naming what to rerun.

    `backend="ray"` runs the jobs as Ray tasks: on a local Ray of `workers` CPUs started (and shut
    down) by this call, or, with `address`, on that running cluster, where its CPUs set how many
    run at once. `pip install 'handoverkit[ray]'` installs Ray."""
    from tqdm import tqdm

    if backend not in BACKENDS:
        raise HandoverkitError(f"unknown batch backend {backend!r}; accepted: {', '.join(BACKENDS)}")
    if address is not None and backend != "ray":
        raise HandoverkitError("an address (--address) is a Ray cluster's: add --backend ray")
    if workers < 1:
        raise HandoverkitError(f"workers (--jobs) must be at least 1, got {workers}")
    jobs = list(jobs)
    kwargs = kwargs or {}
    bar = tqdm(total=len(jobs), desc=desc, unit=unit, disable=not progress)
    try:
        if backend == "ray":
            yield from _run_ray(fn, jobs, workers, kwargs, address, bar)
        elif workers == 1:
            for job in jobs:
                yield fn(job, **kwargs)
                bar.update()
        else:
            yield from _run_local(fn, jobs, workers, kwargs, bar)
    finally:
        bar.close()


def _run_local(fn: Callable[..., R], jobs: list[J], workers: int, kwargs: dict[str, Any], bar: Any) -> Iterator[R]:
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool
    from multiprocessing import get_context

    # An executor, not multiprocessing.Pool: when a worker dies the Pool waits forever for its
    # job, the executor raises BrokenProcessPool. Spawned workers: MuJoCo's renderers and
    # MediaPipe's threads do not survive a fork.
    from handoverkit.plugins import loaded_plugins

    # Spawned workers start with the built-in registries: they load the same user plugins first.
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_start_worker,
                               initargs=(list(loaded_plugins()), os.getpid()))
    finished = False
    try:
        with _one_thread_each():  # the workers are spawned by the submits
            futures = [pool.submit(fn, job, **kwargs) for job in jobs]
        for future in as_completed(futures):
            yield future.result()
            bar.update()
        finished = True
    except BrokenProcessPool:
        raise WorkerDied(_DIED) from None
    finally:
        # A clean end joins the workers (an executor left running prints a traceback at exit);
        # after an error nothing more is waited for.
        pool.shutdown(wait=finished, cancel_futures=not finished)


def _start_worker(plugins: list[str], parent_pid: int) -> None:
    """A worker loads the parent's plugins and ends itself when the parent is gone: a run stopped
    with SIGTERM or SIGKILL gives the executor no chance to stop its workers, which would otherwise
    go on with their episodes and take the machine's cores from the next run."""
    import threading
    import time

    from handoverkit.plugins import load_plugins

    load_plugins(plugins)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


@contextlib.contextmanager
def _one_thread_each() -> Iterator[None]:
    """Processes started in this block get OMP_NUM_THREADS=1 (unless the user set it), as Ray's
    workers do: an episode gains nothing from the BLAS and OpenMP pools that numpy and torch start,
    whose threads spin between calls and take the CPU from the other workers (docs/scaling.md)."""
    if "OMP_NUM_THREADS" in os.environ:
        yield
        return
    os.environ["OMP_NUM_THREADS"] = "1"
    try:
        yield
    finally:
        del os.environ["OMP_NUM_THREADS"]


def _ray_call(sys_path: list[str], plugins: list[str], payload: bytes) -> Any:
    """One job in a Ray worker: the driver's import path and plugins first, then `fn(job, **kwargs)`.

    `fn`, the job and kwargs come pickled, to be unpickled only once the driver's sys.path is in
    place (a function of a script's or a test's module is found as in a spawned local worker)."""
    import handoverkit  # noqa: F401  (MUJOCO_GL before MuJoCo is imported, if the env var was not carried)

    sys.path.extend(p for p in sys_path if p not in sys.path)
    from ray import cloudpickle

    from handoverkit.plugins import load_plugins

    load_plugins(plugins)
    fn, job, kwargs = cloudpickle.loads(payload)
    return fn(job, **kwargs)


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise HandoverkitError(f"the ray backend needs Ray ({exc}): {RAY_EXTRA}") from None
    return ray


def _check_reachable(address: str) -> None:
    """A HOST:PORT that nothing listens on fails in seconds, not after Ray's minutes of retries."""
    import socket

    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or "://" in address:
        return  # "auto", a ray:// client address: left to Ray
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=5).close()
    except OSError as exc:
        raise HandoverkitError(f"no Ray cluster answers at {address} ({exc}): start one there with "
                               f"`ray start --head --port {port}`, or check the address") from None


def _run_ray(fn: Callable[..., R], jobs: list[J], workers: int, kwargs: dict[str, Any], address: str | None,
             bar: Any) -> Iterator[R]:
    import logging

    ray = _import_ray()
    from ray import cloudpickle
    from ray import exceptions as rx

    from handoverkit.plugins import loaded_plugins

    started = not ray.is_initialized()  # a Ray this process already uses is used, and left running
    if started:
        if address is not None:
            _check_reachable(address)
        try:
            if address is None:  # "local": a new Ray, never one that `ray start` left on this machine
                # Bound to loopback: a local Ray serves this process only, never the machine's network.
                ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False,
                         ignore_reinit_error=True, logging_level=logging.WARNING, _node_ip_address="127.0.0.1")
            else:
                ray.init(address=address, log_to_driver=False, ignore_reinit_error=True, logging_level=logging.WARNING)
        except Exception as exc:
            ray.shutdown()  # whatever the failed start left running
            where = f"connect to the Ray cluster at {address}" if address else "start a local Ray"
            raise HandoverkitError(f"cannot {where}: {type(exc).__name__}: {exc}") from None
    died = (rx.WorkerCrashedError, rx.RayActorError, rx.OutOfMemoryError, rx.NodeDiedError, rx.LocalRayletDiedError,
            rx.ObjectLostError, rx.OwnerDiedError)
    # The driver's rendering back end (handoverkit sets EGL unless the user chose), in every worker.
    env = {k: os.environ[k] for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM") if k in os.environ}
    # max_retries=0: a crashed episode is reported, not silently run again.
    task = ray.remote(max_retries=0)(_ray_call).options(runtime_env={"env_vars": env} if env else None)
    sys_path, plugins = [p for p in sys.path if p], list(loaded_plugins())
    pending: list[Any] = []
    lost = 0
    try:
        pending = [task.remote(sys_path, plugins, cloudpickle.dumps((fn, job, kwargs))) for job in jobs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                result = ray.get(done[0])
            except died:
                lost += 1
                note(f"a worker died ({lost} job(s) lost so far); the other jobs go on")
                continue
            except rx.RayTaskError as exc:
                cause = exc.cause
                if isinstance(cause, died):
                    lost += 1
                    note(f"a worker died ({lost} job(s) lost so far); the other jobs go on")
                    continue
                if isinstance(cause, BaseException):
                    raise cause from exc  # the job's own exception; exc holds its remote traceback
                raise
            yield result
            bar.update()
        if lost:
            raise WorkerDied(_DIED)
    finally:
        for ref in pending:  # an error, or the caller stopped early: nothing left running
            with contextlib.suppress(Exception):  # already ended, or its worker gone
                ray.cancel(ref, force=True)
        if started:
            ray.shutdown()


def note(text: str) -> None:
    """A line printed above the progress bar."""
    from tqdm import tqdm

    tqdm.write(text)


__all__ = ["BACKENDS", "WorkerDied", "note", "run_batch"]
