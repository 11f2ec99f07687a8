"""Whether a scene's offer holds: the giver keeps the object in its hand while nobody takes it.

A benchmark episode in which the object rolls off the giver's palm before the robot has moved
measures the scene, not the pipeline: in suite v1, 63 of 700 human-to-robot offers (seeds 0-4)
do not hold for 2 s (on a tilted open palm, 15-30 deg with the seed's jitter, every object rolls
or slides off already while the world settles before t = 0; a tennis ball rolls off a flat palm
jittered by 10 deg; the long box tips off the palm; objects slide off a palm moving in a figure
eight), and 30 v1 episodes ended as object drops before 0.5 simulated seconds. This check runs
the offer alone, the arm held at home, for `settle_s`, and fails it when the object ends up more
than `max_shift_m` from where it sat in the giver's hand (in the palm's frame, so a moving hand
carrying its object passes) or no longer touching the hand in its last `touch_window_s`. It
reads the simulator's truth: it belongs to the judge's side.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handoverkit.bench.episode import episode_world
from handoverkit.core.errors import SceneError
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.world import SimWorld

SETTLE_S = 2.0
MAX_SHIFT_M = 0.05  # an object sliding on a moving palm shifts 3 cm and stays on it
TOUCH_WINDOW_S = 0.2  # a ball on a moving palm leaves it for a few milliseconds at a time


@dataclass(frozen=True, kw_only=True)
class OfferCheck:
    holds: bool
    shift_m: float  # how far the object moved in the palm's frame
    reason: str


def _object_in_palm(world: SimWorld, palm: int) -> np.ndarray:
    d = world.data
    R = d.xmat[palm].reshape(3, 3)
    return R.T @ (d.xpos[world.object_body] - d.xpos[palm])


def check_offer(config: SceneConfig, seed: int, *, settle_s: float = SETTLE_S, max_shift_m: float = MAX_SHIFT_M,
                touch_window_s: float = TOUCH_WINDOW_S) -> OfferCheck:
    """Run the seed's offer (the world `run_episode` would build) for `settle_s` with nobody taking it."""
    if config.giver is None:
        return OfferCheck(holds=True, shift_m=0.0, reason="no giver: a robot-to-human scene")
    try:
        world = episode_world(config, seed)
    except SceneError as exc:
        return OfferCheck(holds=False, shift_m=float("nan"), reason=f"the scene cannot be built: {exc}")
    try:
        q = world.data.qpos[world.arm_qpos].copy()
        palm = world.model.body("giver/palm").id
        start = _object_in_palm(world, palm)
        shift, last_touch = 0.0, 0.0
        for _ in range(int(round(settle_s / world.dt))):
            world.apply_joint_servo(q)
            world.step()
            shift = max(shift, float(np.linalg.norm(_object_in_palm(world, palm) - start)))
            if shift > max_shift_m:
                return OfferCheck(holds=False, shift_m=shift,
                                  reason=f"the object left the giver's hand ({100 * shift:.1f} cm) at {world.time_s:.2f} s")
            if world.object_touches_human():
                last_touch = world.time_s
        if world.time_s - last_touch > touch_window_s:
            return OfferCheck(holds=False, shift_m=shift, reason=f"the object has not touched the giver since {last_touch:.2f} s")
        return OfferCheck(holds=True, shift_m=shift, reason=f"held {settle_s:.1f} s (moved up to {100 * shift:.1f} cm)")
    finally:
        world.close()


__all__ = ["MAX_SHIFT_M", "SETTLE_S", "TOUCH_WINDOW_S", "OfferCheck", "check_offer"]
