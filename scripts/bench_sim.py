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

import argparse
import platform
import sys
import time

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import mujoco
import numpy as np

from handoverkit.core.errors import HandoverkitError
from handoverkit.sim.depth_noise import apply_depth_noise
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

CAMERA = "front"
FRAME_PERIOD_MS = 1000 / 30


def bench_physics(world: SimWorld, seconds: float) -> tuple[float, int]:
    q_home = world.data.qpos[world.arm_qpos].copy()
    n = int(seconds / world.dt)
    t0 = time.perf_counter()
    for _ in range(n):
        world.apply_joint_servo(q_home)
        world.step()
    wall = time.perf_counter() - t0
    return seconds / wall, n


def _percentiles(samples_s: list[float]) -> tuple[float, float]:
    a = np.asarray(samples_s) * 1000
    return float(np.median(a)), float(np.percentile(a, 95))


def bench_render(world: SimWorld, frames: int) -> dict[str, tuple[float, float]]:
    cam = world.camera(CAMERA)
    intr = cam.intrinsics
    r = world._renderer(intr.width_px, intr.height_px)
    parts: dict[str, list[float]] = {"colour": [], "depth": [], "segmentation": [], "depth noise": [], "RGB-D frame (colour + noisy depth)": []}
    world.render(CAMERA)  # warm-up: the first frame builds the GL context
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
        world.render(CAMERA, noise=True)
        parts["RGB-D frame (colour + noisy depth)"].append(time.perf_counter() - t)
    return {k: _percentiles(v) for k, v in parts.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="pinch-banana", help="a registered scene (default pinch-banana)")
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds of physics (default 5)")
    ap.add_argument("--frames", type=int, default=50, help="frames to time (default 50)")
    args = ap.parse_args(argv)
    if args.seconds <= 0 or args.frames < 1:
        print("error: --seconds must be positive and --frames at least 1", file=sys.stderr)
        return 2
    try:
        config = SCENES.get(args.scene)
        t = time.perf_counter()
        scene = build_scene(config)
        build_s = time.perf_counter() - t
        world = SimWorld(scene, seed=0)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    m = world.model
    print(f"machine: {platform.processor() or platform.machine()}, {len(__import__('os').sched_getaffinity(0))} cores, "
          f"MuJoCo {mujoco.__version__}, MUJOCO_GL={__import__('os').environ.get('MUJOCO_GL')}")
    print(f"scene {args.scene}: {m.nbody} bodies, {m.ngeom} geoms, {m.nv} dofs, {m.nu} actuators, "
          f"timestep {world.dt * 1000:.1f} ms; compiled in {build_s:.2f} s")
    rtf, n = bench_physics(world, args.seconds)
    print(f"physics: {n} steps, real-time factor {rtf:.2f}x ({1000 * args.seconds / rtf / n:.3f} ms per step)")
    intr = world.camera(CAMERA).intrinsics
    print(f"rendering {intr.width_px}x{intr.height_px} from '{CAMERA}' ({world.camera(CAMERA).model.name}), "
          f"{args.frames} frames, median / p95 ms, ratio to a 30 Hz frame period:")
    for part, (med, p95) in bench_render(world, args.frames).items():
        print(f"  {part:36s} {med:7.1f} / {p95:7.1f} ms   {med / FRAME_PERIOD_MS:5.2f}x")
    world.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
