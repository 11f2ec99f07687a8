"""Two handover environments stepped in parallel (gymnasium.vector.AsyncVectorEnv, one process each).

    .venv/bin/python scripts/gym_vector_example.py [--env handoverkit/ParallelJawHandover-v0] [--steps 200] [--episode-s 4]

Random actions; prints the batched observation's shapes, the episodes that ended and how (a worker
resets its environment on the step after an episode ends: Gymnasium's next-step autoreset), and
environment steps per second over both workers.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from functools import partial

import gymnasium
import numpy as np

import handoverkit.envs
from handoverkit.core.errors import HandoverkitError
from handoverkit.messages import fail


def make_vector_env(env_id: str, workers: int = 2, **options) -> gymnasium.vector.AsyncVectorEnv:
    """`workers` copies of `env_id`, each in its own process. Spawned, not forked, as the batch
    runner's workers are (handoverkit/batch.py): MuJoCo's renderers do not survive a fork. A spawned
    worker starts with Gymnasium's own registry: the module-prefixed id makes it import
    handoverkit.envs, which registers the environments there."""
    handoverkit.envs.ENV_TASKS.get(env_id)  # an unknown id fails here, listing the registered ones
    make = partial(gymnasium.make, f"handoverkit.envs:{env_id}", **options)
    return gymnasium.vector.AsyncVectorEnv([make] * workers, context="spawn")


def run(env_id: str, steps: int, workers: int, width_px: int, episode_s: float, seed: int) -> dict:
    envs = make_vector_env(env_id, workers, image_width_px=width_px, max_episode_s=episode_s)
    try:
        obs, _ = envs.reset(seed=seed)
        envs.action_space.seed(seed)
        shapes = {k: v.shape for k, v in obs.items()}
        ended: Counter[str] = Counter()
        returns: list[float] = []
        running = np.zeros(workers)
        done = np.zeros(workers, dtype=bool)
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
            running += np.where(done, 0.0, reward)  # a step after an end is the worker's reset: no reward of the episode
            for i in np.flatnonzero((terminated | truncated) & ~done):
                ended[str(info["status"][i])] += 1
                returns.append(float(running[i]))
            running[done] = 0.0
            done = terminated | truncated
        wall_s = time.perf_counter() - t0
    finally:
        envs.close()
    return {"shapes": shapes, "ended": dict(ended), "returns": returns, "steps_per_s": steps * workers / wall_s}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="handoverkit/ParallelJawHandover-v0", help="a registered handoverkit environment")
    ap.add_argument("--steps", type=int, default=200, help="vector steps (default 200: 10 simulated seconds each)")
    ap.add_argument("--episode-s", type=float, default=4.0, help="simulated seconds before an episode is truncated (default 4)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--width", type=int, default=64, help="camera image width in pixels (default 64)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.steps < 1 or args.workers < 1:
        ap.error("--steps and --workers must be at least 1")
    try:
        out = run(args.env, args.steps, args.workers, args.width, args.episode_s, args.seed)
    except HandoverkitError as exc:
        return fail(str(exc))  # one line, as the handoverkit command prints it
    print(f"{args.workers} workers of {args.env}; batched observation:")
    for key, shape in out["shapes"].items():
        print(f"  {key}: {shape}")
    ended = ", ".join(f"{n} {s}" for s, n in sorted(out["ended"].items())) or "none"
    mean = f", mean return {np.mean(out['returns']):.3f}" if out["returns"] else ""
    print(f"{args.steps} steps: episodes ended: {ended}{mean}; {out['steps_per_s']:.1f} environment steps/s "
          f"over the {args.workers} workers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
