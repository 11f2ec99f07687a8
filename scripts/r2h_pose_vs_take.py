"""Where a robot-to-human orientation goes wrong: the pose perception estimated (against the object's
true pose at the start) beside the orientation the receiver got, per seeded episode.

    .venv/bin/python scripts/r2h_pose_vs_take.py knife --policy r2h-rule --seeds 4

A right pose with a wrong take means the failure is in the execution (where the grasp lands on
the object, the object turning in the jaw), not in perception.
"""
import argparse
import sys

import numpy as np

import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.pipelines import PIPELINES
from handoverkit.sim.scenes import compose


def _yaw_deg(q) -> float:
    w, x, y, z = q
    return float(np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("object", help="an object of the robot-to-human scene (see `handoverkit scene list`)")
    p.add_argument("--policy", default="r2h-rule", help="r2h-rule, r2h-observation or r2h-random")
    p.add_argument("--scene", default="robot-to-human-hammer")
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="pipeline settings")
    args = p.parse_args()
    held: dict = {}

    def make():
        held["policy"] = PIPELINES.get(args.policy).build(overrides=tuple(args.set))
        return held["policy"]

    def first_step(world) -> None:
        if "quat" not in held:
            held["quat"] = world.data.xquat[world.object_body].copy()
            held["pos"] = world.data.xpos[world.object_body].copy()

    for seed in range(args.seeds):
        for key in ("quat", "pos"):
            held.pop(key, None)
        out = run_episode(EpisodeSpec(scene_name=args.scene, scene=compose(args.scene, object=args.object), seed=seed),
                          make, on_step=first_step)
        strategy = getattr(held["policy"], "strategy", held["policy"])
        seen = [t for t in getattr(strategy, "trace", []) if "labels" in t]
        orientation = (out.metrics.get("r2h") or {}).get("orientation") or {}
        if not seen:
            print(f"seed {seed}: {out.status.value} (no estimate)")
            continue
        T = np.asarray(seen[0]["T_world_object"], float)
        q = T[3:] / np.linalg.norm(T[3:])
        rot = np.degrees(2 * np.arccos(min(1.0, abs(float(q @ held["quat"])))))
        angle = orientation.get("handle_deg", orientation.get("tilt_deg"))
        print(f"seed {seed}: {out.status.value:18s} labels {seen[0]['labels']} source {seen[0]['source']}: "
              f"position error {100 * np.linalg.norm(T[:3] - held['pos']):.1f} cm, rotation error {rot:.1f} deg "
              f"(yaw {_yaw_deg(q):.0f} vs {_yaw_deg(held['quat']):.0f}); at the take: {orientation.get('rule')} "
              f"{angle} deg, correct {orientation.get('correct')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
