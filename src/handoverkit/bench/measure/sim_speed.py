"""Speed of the simulated world: physics real-time factor and milliseconds per RGB-D frame.

    .venv/bin/python scripts/bench_sim.py [--scene pinch-banana] [--seconds 5] [--frames 50]

Physics: the full scene (arm under the computed-torque joint servo that the oracle uses every
step, end-effector, giver hand with its posture servos and grip, object, contacts), stepped for
`--seconds` simulated seconds with no rendering; the real-time factor is simulated time over wall
time (above 1 is faster than real time).

Rendering: 640x480 frames from the scene's front camera (RealSense D435 model), timed per part:
colour, depth, segmentation, the depth-noise model, and the whole RGB-D frame as a pipeline gets
it (`SimWorld.render` with noise). The median and 95th percentile over `--frames` frames are
printed, with the ratio to a 30 Hz camera's frame period.
"""
from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from handoverkit.core.errors import ConfigError
from handoverkit.sim.depth_noise import apply_depth_noise
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

CAMERA = "front"
FRAME_PERIOD_MS = 1000 / 30
RENDER_PARTS = ("colour", "depth", "segmentation", "depth noise", "RGB-D frame (colour + noisy depth)")


def machine_line() -> str:
    """The processor, the cores this process may use, MuJoCo's version and its GL back end."""
    return (f"machine: {platform.processor() or platform.machine()}, {len(os.sched_getaffinity(0))} cores, "
            f"MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}")


def bench_physics(world: SimWorld, seconds: float) -> tuple[float, int]:
    """Step `world` for `seconds` simulated seconds under the joint servo: (real-time factor, steps)."""
    q_home = world.data.qpos[world.arm_qpos].copy()
    n = int(seconds / world.dt)
    t0 = time.perf_counter()
    for _ in range(n):
        world.apply_joint_servo(q_home)
        world.step()
    wall = time.perf_counter() - t0
    return seconds / wall, n


def percentiles_ms(samples_s: list[float]) -> tuple[float, float]:
    """Median and 95th percentile of durations in seconds, in milliseconds."""
    a = np.asarray(samples_s) * 1000
    return float(np.median(a)), float(np.percentile(a, 95))


def bench_render(world: SimWorld, frames: int, camera: str = CAMERA) -> dict[str, tuple[float, float]]:
    """Median and p95 milliseconds per part of a frame (`RENDER_PARTS`) over `frames` frames."""
    cam = world.camera(camera)
    intr = cam.intrinsics
    r = world._renderer(intr.width_px, intr.height_px)
    parts: dict[str, list[float]] = {p: [] for p in RENDER_PARTS}
    world.render(camera)  # warm-up: the first frame builds the GL context
    for _ in range(frames):
        world.step()  # a moving scene, so nothing is cached between frames
        t = time.perf_counter()
        r.update_scene(world.data, camera=cam.mj_name)
        r.render()
        parts["colour"].append(time.perf_counter() - t)
        t = time.perf_counter()
        r.enable_depth_rendering()
        r.update_scene(world.data, camera=cam.mj_name)
        depth = r.render()
        r.disable_depth_rendering()
        parts["depth"].append(time.perf_counter() - t)
        t = time.perf_counter()
        r.enable_segmentation_rendering()
        r.update_scene(world.data, camera=cam.mj_name)
        r.render()
        r.disable_segmentation_rendering()
        parts["segmentation"].append(time.perf_counter() - t)
        t = time.perf_counter()
        apply_depth_noise(depth.astype(np.float32), cam.model.noise, world.rng,
                          depth_min_m=cam.model.depth_min_m, depth_max_m=cam.model.depth_max_m)
        parts["depth noise"].append(time.perf_counter() - t)
        t = time.perf_counter()
        world.render(camera, noise=True)
        parts["RGB-D frame (colour + noisy depth)"].append(time.perf_counter() - t)
    return {k: percentiles_ms(v) for k, v in parts.items()}


@dataclass(frozen=True, kw_only=True)
class SimSpeed:
    """What `measure_sim_speed` found; `summary_lines()` is the script's report."""

    scene: str
    machine: str
    bodies: int
    geoms: int
    dofs: int
    actuators: int
    timestep_s: float
    build_s: float
    seconds: float
    real_time_factor: float
    steps: int
    camera: str
    camera_model: str
    width_px: int
    height_px: int
    frames: int
    render_ms: dict[str, tuple[float, float]]  # part -> (median, p95)

    def summary_lines(self) -> list[str]:
        lines = [self.machine,
                 f"scene {self.scene}: {self.bodies} bodies, {self.geoms} geoms, {self.dofs} dofs, {self.actuators} actuators, "
                 f"timestep {self.timestep_s * 1000:.1f} ms; compiled in {self.build_s:.2f} s",
                 f"physics: {self.steps} steps, real-time factor {self.real_time_factor:.2f}x "
                 f"({1000 * self.seconds / self.real_time_factor / self.steps:.3f} ms per step)",
                 f"rendering {self.width_px}x{self.height_px} from '{self.camera}' ({self.camera_model}), "
                 f"{self.frames} frames, median / p95 ms, ratio to a 30 Hz frame period:"]
        for part, (med, p95) in self.render_ms.items():
            lines.append(f"  {part:36s} {med:7.1f} / {p95:7.1f} ms   {med / FRAME_PERIOD_MS:5.2f}x")
        return lines


def measure_sim_speed(scene: str = "pinch-banana", seconds: float = 5.0, frames: int = 50) -> SimSpeed:
    """Build the registered `scene` (world seed 0), time its physics for `seconds`, then `frames` frames."""
    if seconds <= 0 or frames < 1:
        raise ConfigError(f"seconds must be positive and frames at least 1, got {seconds} and {frames}")
    config = SCENES.get(scene)
    t = time.perf_counter()
    built = build_scene(config)
    build_s = time.perf_counter() - t
    world = SimWorld(built, seed=0)
    try:
        m = world.model
        machine = machine_line()
        rtf, n = bench_physics(world, seconds)
        cam = world.camera(CAMERA)
        render_ms = bench_render(world, frames)
        return SimSpeed(scene=scene, machine=machine, bodies=m.nbody, geoms=m.ngeom, dofs=m.nv, actuators=m.nu,
                        timestep_s=world.dt, build_s=build_s, seconds=seconds, real_time_factor=rtf, steps=n,
                        camera=CAMERA, camera_model=cam.model.name, width_px=cam.intrinsics.width_px,
                        height_px=cam.intrinsics.height_px, frames=frames, render_ms=render_ms)
    finally:
        world.close()
