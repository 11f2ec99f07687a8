"""Potentials for the dense reward, read from the simulator's truth (as the judge reads it; the
agent never sees them): the reward adds `shaping` x (potential after a step - potential before),
which leaves the best policy what it was (potential-based shaping) and tells a learner early
whether it is getting closer.

Human to robot: minus the tool's distance to the object, plus a bonus while the robot holds it,
plus a bonus once the giver has let go, then minus the object's distance to the goal.
Robot to human: minus the tool's distance to the object, plus a bonus while the robot holds it
and for lifting it off the table (up to `LIFT_M`); once the receiver holds it, the most of those
plus a bonus, whatever the robot does (so that letting go costs nothing).
"""
from __future__ import annotations

import numpy as np

from handoverkit.sim.world import GiverState, SimWorld

HOLD_BONUS = 1.0
RELEASE_BONUS = 1.0
TAKE_BONUS = 1.0
LIFT_M = 0.15  # lifting the object this far earns the whole lift bonus (= HOLD_BONUS)


class Potential:
    """One episode's potential; made when the episode starts (the object's height then is its rest)."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.robot_to_human = world.scene.config.giver is None
        self.rest_z_m = float(world.data.xpos[world.object_body][2])
        self.goal_m = np.asarray(world.scene.config.goal_position_m, float)

    def __call__(self) -> float:
        w = self.world
        obj = w.data.xpos[w.object_body]
        if self.robot_to_human and w.receiver_holds_object():
            return 2 * HOLD_BONUS + TAKE_BONUS  # the most the robot's part earns: letting go then costs nothing
        phi = -float(np.linalg.norm(w.data.site_xpos[w.tcp_site] - obj))
        held = w.robot_holds_object()
        if self.robot_to_human:
            return phi + (HOLD_BONUS * (1.0 + float(np.clip((obj[2] - self.rest_z_m) / LIFT_M, 0.0, 1.0))) if held else 0.0)
        if held:
            phi += HOLD_BONUS
        if w.giver_state is GiverState.RELEASED:
            phi += RELEASE_BONUS - float(np.linalg.norm(obj - self.goal_m))
        return phi


__all__ = ["Potential"]
