"""Environment steps per second of every registered handover environment, one process, random actions.

    .venv/bin/python scripts/gym_env_speed.py [--steps 100] [--width 96]

Each environment twice: with its default cameras (colour and depth at --width pixels) and without
cameras (proprioception only). A step is `control_period_s` (0.05 s) of simulated time: 25 physics
steps, the judge after each, and the observation once. The reset (the scene built afresh for the
episode's offer) is timed on its own.
"""
from __future__ import annotations

import argparse
import sys
import time

import gymnasium

import handoverkit.envs
from handoverkit.core.errors import HandoverkitError
from handoverkit.messages import fail


def measure(env_id: str, steps: int, **options) -> tuple[float, float]:
    """(seconds per reset, steps per second) over `steps` random steps, resetting when an episode ends."""
    env = gymnasium.make(env_id, **options)
    try:
        env.action_space.seed(0)
        t0 = time.perf_counter()
        env.reset(seed=0)
        reset_s = time.perf_counter() - t0
        taken, stepping_s = 0, 0.0
        while taken < steps:
            t0 = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            stepping_s += time.perf_counter() - t0
            taken += 1
            if terminated or truncated:
                env.reset()
    finally:
        env.close()
    return reset_s, taken / stepping_s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--width", type=int, default=96, help="camera image width in pixels (default 96, the environments' own)")
    args = ap.parse_args(argv)
    if args.steps < 1:
        ap.error("--steps must be at least 1")
    print("| environment | cameras | reset s | steps/s | simulated s per wall s |")
    print("|---|---|---|---|---|")
    try:
        for env_id in handoverkit.envs.ENV_TASKS:
            task = handoverkit.envs.ENV_TASKS.get(env_id)
            for cameras in (task.config.cameras, ()):
                reset_s, rate = measure(env_id, args.steps, cameras=cameras, image_width_px=args.width)
                shown = f"{', '.join(cameras)} at {args.width} px" if cameras else "none"
                print(f"| {env_id} | {shown} | {reset_s:.2f} | {rate:.1f} | {rate * task.config.control_period_s:.2f} |")
    except HandoverkitError as exc:
        return fail(str(exc))  # one line, as the handoverkit command prints it
    return 0


if __name__ == "__main__":
    sys.exit(main())
