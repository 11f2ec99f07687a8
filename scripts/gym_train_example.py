"""Train a small policy on the simplest handover environment for a few minutes, and compare it with random actions.

    .venv/bin/python scripts/gym_train_example.py [--rounds 12] [--episodes 20] [--out policy.json]

The environment: handoverkit/ParallelJawHandover-v0 without cameras (proprioception only: the tool's
position and the jaw), 6 simulated seconds an episode, the default reward (the judge's statuses and
the dense shaping). The policy, 9 numbers: a point (from the tool's start) and a gain, the tool's
linear velocity tanh(gain x (point - offset)); the jaw's closure command a logistic of a linear
function of the tool's offset and the measured closure; the tool's orientation is held. It is
trained by the cross-entropy method: each round, candidates drawn around the current mean each run
the same episodes, and the best few become the next mean.

It sees no image, so it cannot know where this episode's offer is: it learns where offers lie on
average (the benchmark's offers vary by a few centimetres) and when to close. Random and trained are
then measured on the same held-out episodes (episode seeds 10000 and on, a different offer each),
and the mean return of each is printed.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np
from numpy.typing import NDArray

import handoverkit.envs  # noqa: F401  (registers the environments)
from handoverkit.core.errors import HandoverkitError
from handoverkit.messages import fail

ENV_ID = "handoverkit/ParallelJawHandover-v0"
ENV_OPTIONS = {"cameras": (), "max_episode_s": 6.0}
EVAL_SEED0 = 10_000  # held-out episodes: training draws its episodes below this
UNIT_M = 0.1  # the policy's positions are in tenths of a metre, so that its weights are all of order 1
# The parameters: the point to go to (3, from the tool's start), the gain toward it, and the closing
# rule's weights on the tool's offset (3), the measured closure and a bias.
INITIAL_MEAN = np.array([0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, -2.0])  # hold still, jaw open
INITIAL_STD = np.array([1.5, 1.5, 1.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
STD_FLOOR = 0.3


def policy_action(params: NDArray[np.float64], obs: dict[str, NDArray], start_m: NDArray) -> NDArray[np.float32]:
    """Linear in the tool's offset: velocity tanh(gain x (point - offset)), closure logistic(w . [offset, closure, 1])."""
    offset = (obs["tool_position_m"].astype(float) - start_m) / UNIT_M
    point, gain, w = params[:3], params[3], params[4:]
    action = np.zeros(7, np.float32)
    action[:3] = np.tanh(gain * (point - offset))
    action[6] = 1.0 / (1.0 + np.exp(-float(w @ np.concatenate([offset, [float(obs["effector"][1]), 1.0]]))))
    return action


def episode_return(env: gymnasium.Env, params: NDArray[np.float64] | None, episode_seed: int,
                   rng: np.random.Generator) -> tuple[float, str]:
    """One episode; `params` None: uniformly random actions."""
    obs, _ = env.reset(options={"episode_seed": episode_seed})
    start = obs["tool_position_m"].astype(float)
    total = 0.0
    while True:
        action = (rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32) if params is None
                  else policy_action(params, obs, start))
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        if terminated or truncated:
            return total, str(info["status"])


def train(env: gymnasium.Env, rounds: int, max_minutes: float, population: int, elites: int, per_candidate: int,
          seed: int, log=print) -> tuple[NDArray[np.float64], list[dict]]:
    """`rounds` rounds (the same policy for the same seed, however fast the machine), fewer if `max_minutes` of wall
    time run out first."""
    rng = np.random.default_rng(seed)
    mean, std = INITIAL_MEAN.copy(), INITIAL_STD.copy()
    history: list[dict] = []
    t0 = time.perf_counter()
    for round_ in range(1, rounds + 1):
        if time.perf_counter() - t0 > max_minutes * 60:
            log(f"stopped after {round_ - 1} rounds: --max-minutes {max_minutes:g} reached")
            break
        # every candidate of a round meets the same offers: their scores differ by the policy alone
        episodes = [int(e) for e in rng.integers(EVAL_SEED0, size=per_candidate)]
        candidates = mean + std * rng.standard_normal((population, mean.size))
        candidates[0] = mean  # the current mean competes too
        scores = np.array([np.mean([episode_return(env, c, e, rng)[0] for e in episodes]) for c in candidates])
        best = candidates[np.argsort(scores)[::-1][:elites]]
        mean = best.mean(axis=0)
        std = np.maximum(best.std(axis=0), STD_FLOOR)  # the search keeps looking around: few elites agree early
        history.append({"round": round_, "best": float(scores.max()), "mean": float(scores.mean()),
                        "elapsed_s": round(time.perf_counter() - t0, 1)})
        log(f"round {round_}: best {scores.max():.3f}, mean {scores.mean():.3f} ({time.perf_counter() - t0:.0f} s)")
    return mean, history


def evaluate(env: gymnasium.Env, params: NDArray[np.float64] | None, episodes: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    results = [episode_return(env, params, EVAL_SEED0 + k, rng) for k in range(episodes)]
    returns = np.array([r for r, _ in results])
    statuses: dict[str, int] = {}
    for _, s in results:
        statuses[s] = statuses.get(s, 0) + 1
    return {"mean_return": float(returns.mean()), "std_return": float(returns.std()), "statuses": statuses}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=12, help="rounds of the cross-entropy method (default 12: about 3 minutes "
                    "on a 2-core machine)")
    ap.add_argument("--max-minutes", type=float, default=30.0, help="stop training after this much wall time (default 30)")
    ap.add_argument("--episodes", type=int, default=20, help="held-out episodes each for random and trained (default 20)")
    ap.add_argument("--population", type=int, default=10, help="candidates per round (default 10)")
    ap.add_argument("--elites", type=int, default=3, help="the best this many make the next mean (default 3)")
    ap.add_argument("--per-candidate", type=int, default=2, help="episodes (offers) each candidate is scored on (default 2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, help="write the trained parameters and the figures here (JSON)")
    args = ap.parse_args(argv)
    if args.rounds < 1 or args.max_minutes <= 0 or args.episodes < 1 or args.per_candidate < 1 \
            or not 1 <= args.elites < args.population:
        ap.error("--rounds, --episodes and --per-candidate must be at least 1, --max-minutes positive, "
                 "and 1 <= --elites < --population")
    try:
        env = gymnasium.make(ENV_ID, **ENV_OPTIONS)
        try:
            t0 = time.perf_counter()
            params, history = train(env, args.rounds, args.max_minutes, args.population, args.elites,
                                    args.per_candidate, args.seed, log=lambda line: print(line, flush=True))
            train_s = time.perf_counter() - t0
            random_result = evaluate(env, None, args.episodes, args.seed)
            trained_result = evaluate(env, params, args.episodes, args.seed)
        finally:
            env.close()
    except HandoverkitError as exc:
        return fail(str(exc))  # one line, as the handoverkit command prints it
    for name, r in (("random", random_result), ("trained", trained_result)):
        statuses = ", ".join(f"{n} {s}" for s, n in sorted(r["statuses"].items()))
        print(f"{name}: mean return {r['mean_return']:.3f} (std {r['std_return']:.3f}) over {args.episodes} "
              f"held-out episodes; {statuses}")
    print(f"trained for {train_s:.0f} s ({len(history)} rounds of {args.population} candidates x {args.per_candidate} episodes)")
    if args.out is not None:
        args.out.write_text(json.dumps({"env": ENV_ID, "options": {**ENV_OPTIONS, "cameras": []},
                                        "params": params.tolist(), "random": random_result,
                                        "trained": trained_result, "history": history}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
