"""The one batch runner, on both back ends: the same outcomes as a serial run for the same seeds, a
worker that dies reported as WorkerDied (after the results that ended), a job's own error raised as
itself. The Ray tests skip where Ray is not installed (`pip install 'handoverkit[ray]'`)."""
import os
import sys
import time

import pytest

from handoverkit.batch import WorkerDied, run_batch
from handoverkit.bench.episode import EpisodeJob, EpisodeSpec, run_job
from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.sim.scenes import SCENES

SEEDS = (0, 1, 2)


def _jobs() -> list[EpisodeJob]:
    scene = SCENES.get("pinch-banana")
    return [EpisodeJob(spec=EpisodeSpec(scene_name="pinch-banana", scene=scene, seed=s, max_sim_s=3.0),
                       policy="oracle-parallel-jaw") for s in SEEDS]


def _facts(outcomes) -> dict:
    """What must not depend on where an episode ran: everything but the wall-clock timings."""
    return {o.seed: (o.episode_id, o.status, o.reason, o.timings.sim_time_s, o.release_time_s, o.max_human_force_n,
                     [tuple(e) for e in o.events], o.metrics) for o in outcomes}


@pytest.fixture(scope="module")
def serial():
    return _facts(run_batch(run_job, _jobs(), progress=False))


def _job(x):
    """A module-level job (it pickles): 'die' kills its own worker process, 'boom' raises."""
    if x == "die":
        time.sleep(1.0)  # the quick jobs end (and are yielded) first
        os._exit(1)
    if x == "boom":
        raise ConfigError("boom: a job's own error")
    return x


def _render(seed):
    """A frame rendered inside the worker: MuJoCo's headless back end must be set up there too."""
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    world = SimWorld(build_scene(SCENES.get("pinch-banana")), seed=seed)
    try:
        frame, _ = world.render("front")
        return os.environ.get("MUJOCO_GL"), frame.rgb.shape, int(frame.rgb.max()), float(frame.depth_m.max())
    finally:
        world.close()


def _collect(it, into: list):
    for r in it:
        into.append(r)


@pytest.mark.episode
@pytest.mark.sim
def test_local_processes_give_the_serial_outcomes(serial):
    facts = _facts(run_batch(run_job, _jobs(), workers=2, progress=False))
    assert facts == serial
    assert {s for s, f in serial.items()} == set(SEEDS) and all(f[3] > 2.9 for f in serial.values())


def test_a_dead_local_worker_is_reported_after_the_finished_results():
    got: list = []
    t = time.perf_counter()
    with pytest.raises(WorkerDied, match="--resume"):
        _collect(run_batch(_job, [1, 2, "die"], workers=2, progress=False), got)
    assert sorted(got) == [1, 2] and time.perf_counter() - t < 60


def test_a_jobs_own_error_is_raised_as_itself_locally():
    with pytest.raises(ConfigError, match="boom") as info:
        list(run_batch(_job, [1, "boom"], workers=2, progress=False))
    assert type(info.value) is ConfigError


def test_backend_and_address_are_checked():
    with pytest.raises(HandoverkitError, match="accepted: local, ray"):
        list(run_batch(_job, [1], backend="dask"))
    with pytest.raises(HandoverkitError, match="--backend ray"):
        list(run_batch(_job, [1], address="127.0.0.9:6379"))


def test_without_ray_the_ray_backend_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as if it were not installed
    with pytest.raises(HandoverkitError, match=r"pip install 'handoverkit\[ray\]'"):
        list(run_batch(_job, [1], backend="ray"))


@pytest.mark.episode
@pytest.mark.sim
def test_ray_gives_the_serial_outcomes_and_shuts_down_the_ray_it_started(serial):
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    facts = _facts(run_batch(run_job, _jobs(), workers=2, progress=False, backend="ray"))
    assert facts == serial
    assert not ray.is_initialized()


def test_an_address_where_no_cluster_answers_fails_at_once():
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()  # (a Ray already started is used whatever the address)
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t = time.perf_counter()
    with pytest.raises(HandoverkitError, match=f"no Ray cluster answers at 127.0.0.1:{port}"):
        list(run_batch(_job, [1], backend="ray", address=f"127.0.0.1:{port}"))
    assert time.perf_counter() - t < 10


@pytest.fixture(scope="module")
def ray_session():
    """One local Ray for the tests below: run_batch uses a Ray already started and leaves it running."""
    ray = pytest.importorskip("ray")
    import logging

    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    yield ray
    ray.shutdown()


def test_a_dead_ray_worker_is_reported_after_the_other_results(ray_session):
    got: list = []
    t = time.perf_counter()
    with pytest.raises(WorkerDied, match="--resume"):
        _collect(run_batch(_job, [1, 2, "die", 3], workers=2, progress=False, backend="ray"), got)
    # max_retries=0: the dead job is not run again (a retried one would die again and again: the run
    # would not end); the jobs beside it all end and are yielded first. The bound is for a hang, far
    # above the run's time on a loaded machine (55 s seen), not a speed check.
    assert sorted(got) == [1, 2, 3] and time.perf_counter() - t < 240
    assert ray_session.is_initialized()  # not this call's Ray: left running


def test_a_jobs_own_error_is_raised_as_itself_on_ray(ray_session):
    with pytest.raises(ConfigError, match="boom") as info:
        list(run_batch(_job, [1, "boom"], workers=2, progress=False, backend="ray"))
    assert type(info.value) is ConfigError


@pytest.mark.sim
def test_ray_workers_render(ray_session):
    (gl, shape, top, far), = run_batch(_render, [0], progress=False, backend="ray")
    assert gl == os.environ["MUJOCO_GL"] and shape[2] == 3 and top > 0 and far > 0


def test_the_speed_report():
    from handoverkit.bench.measure.batch_speed import BatchSpeed, ModeTiming, measure_batch_speed

    t = (ModeTiming(mode="serial", cores=1, wall_s=100.0, startup_s=None, cpu_s=10.0),
         ModeTiming(mode="local", cores=2, wall_s=60.0, startup_s=3.0, cpu_s=12.0),
         ModeTiming(mode="ray", cores=2, wall_s=50.0, startup_s=8.0, cpu_s=18.0))
    r = BatchSpeed(machine="machine: x", scene="pinch-banana", policy="oracle-parallel-jaw", episodes=8,
                   statuses={"success": 7, "object_drop": 1}, mean_sim_s=12.0, same_outcomes=True,
                   load_before=(1.0, 1.0, 1.0), load_after=(2.0, 2.0, 2.0), timings=t)
    assert (r.per_hour(t[0]), r.speedup(t[2]), r.per_core_hour(t[1])) == (288, 2.0, 240)
    lines = r.summary_lines()
    assert "object_drop 1, success 7" in lines[2] and lines[3].endswith(": yes")
    assert lines[-4].split() == ["serial", "1", "process", "100.0", "-", "288", "1.00x", "288", "10.0"]
    assert lines[-2].split() == ["ray", "2", "Ray", "workers", "50.0", "8.0", "576", "2.00x", "288", "18.0"]
    assert r.worker_cpu_s() == 15.0 and lines[-1].endswith("worker: 15.0 s, so a core of its own runs about 240 episodes per hour")
    with pytest.raises(ConfigError):
        measure_batch_speed(episodes=0)
    with pytest.raises(ConfigError, match="start with serial"):
        measure_batch_speed(modes=("local",))


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    return out


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table from /proc")
def test_local_workers_end_when_the_run_is_killed():
    import signal
    import subprocess

    code = "import time; from handoverkit.bench.batch import run_batch; list(run_batch(time.sleep, [60, 60], workers=2))"
    parent = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 60
        while len(workers := [c for c in _children(parent.pid) if "spawn" in open(f"/proc/{c}/cmdline").read()]) < 2:
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.2)
        time.sleep(3.0)  # past the workers' start-up, sleeping in their jobs
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 15
        while any(os.path.exists(f"/proc/{w}") and "spawn" in open(f"/proc/{w}/cmdline").read() for w in workers):
            assert time.monotonic() < deadline, "workers outlived their killed parent"
            time.sleep(0.2)
    finally:
        if parent.poll() is None:
            parent.kill()
