"""Faults to inject into episodes: what goes wrong with sensors, planners, people and objects.

A sensor or planner fault wraps the episode's robot (`FaultyRobot`), so a pipeline meets it
exactly where it would meet a real one: a camera read that raises `SensorError`, a frozen or
late frame, holes in the depth, a hand that is not seen or seen in the wrong place, a depth image
misregistered against the colour one (a wrong object mask), a biased and noisy wrist sensor, a
planner that times out. A person or object fault acts on the simulated world every control
period: a giver who jerks the hand, withdraws it, pushes it against the robot or never lets go,
and an object pulled out of a closed hand. Each is seeded by the episode's seed.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from handoverkit.control.robots.base import Robot, Wrench
from handoverkit.control.robots.passthrough import PassThroughRobot
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import PlanningError, SensorError
from handoverkit.core.registry import Registry
from handoverkit.sensors.base import CameraSource


@dataclass(frozen=True)
class Fault:
    name: str
    summary: str
    frame: Callable[[RGBDFrame, np.random.Generator, dict], RGBDFrame] | None = None  # per camera read
    wrench_bias_n: float = 0.0  # a constant bias on the wrist force, random direction
    wrench_noise_n: float = 0.0  # white noise on every reading
    planner_fail_p: float = 0.0  # chance that a planning call times out
    world: Callable[[Any, np.random.Generator, dict], None] | None = None  # per period, on the SimWorld
    needs_giver: bool = False  # only in human-to-robot scenes

    @property
    def wraps_robot(self) -> bool:
        """Whether the fault acts through the robot (its cameras, wrist sensor or planner)."""
        return bool(self.frame or self.wrench_noise_n or self.wrench_bias_n or self.planner_fail_p)


# ---- camera faults ----------------------------------------------------------------------------

def _drop(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    if rng.random() < 0.3:
        raise SensorError(f"camera {frame.camera_name!r}: frame dropped (injected fault)")
    return frame


def _freeze(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    until, last = state.get("until", -1.0), state.get("last")
    if last is not None and frame.timestamp_s < until:
        return last
    if rng.random() < 0.1:  # a stall of half a second to a second, returning the same frame
        state["until"] = frame.timestamp_s + float(rng.uniform(0.5, 1.0))
    state["last"] = frame
    return frame


def _holes(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    depth = frame.depth_m.copy()
    h, w = depth.shape
    for _ in range(int(rng.integers(3, 7))):
        hh, ww = int(h * rng.uniform(0.1, 0.25)), int(w * rng.uniform(0.1, 0.25))
        y, x = int(rng.integers(0, h - hh)), int(rng.integers(0, w - ww))
        depth[y:y + hh, x:x + ww] = 0.0
    return replace(frame, depth_m=depth)


def _delay(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    delay = state.setdefault("delay_s", float(rng.uniform(0.1, 0.3)))
    buffer: list[RGBDFrame] = state.setdefault("buffer", [])
    buffer.append(frame)
    while len(buffer) > 1 and buffer[1].timestamp_s <= frame.timestamp_s - delay:
        buffer.pop(0)
    return buffer[0]  # the newest frame at least `delay` old (or the oldest there is)


def _missed_hand(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    from handoverkit.perception.skin import skin_mask

    if rng.random() < 0.5:
        rgb = frame.rgb.copy()
        rgb[skin_mask(rgb)] = 128  # the hand painted out: no detector finds it
        return replace(frame, rgb=rgb)
    return frame


def _wrong_hand(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    if rng.random() < 0.3:  # the colour image mirrored: a hand is found, at the wrong place
        return replace(frame, rgb=np.ascontiguousarray(frame.rgb[:, ::-1]))
    return frame


def _misregistered(frame: RGBDFrame, rng: np.random.Generator, state: dict) -> RGBDFrame:
    shift = state.setdefault("shift_px", int(rng.choice([-1, 1]) * rng.integers(10, 20)))
    depth = np.roll(frame.depth_m, shift, axis=1)  # the object mask lands beside the object
    return replace(frame, depth_m=np.ascontiguousarray(depth))


# ---- world faults -----------------------------------------------------------------------------

def _when(state: dict, rng: np.random.Generator, lo: float = 1.5, hi: float = 4.0) -> float:
    return state.setdefault("t0", float(rng.uniform(lo, hi)))


def _jerk(world: Any, rng: np.random.Generator, state: dict) -> None:
    t0 = _when(state, rng)
    direction = state.setdefault("dir", np.array([*rng.normal(size=2), 0.0]))
    on = t0 <= world.time_s < t0 + 0.4
    world.giver_offset_m = 0.05 * direction / np.linalg.norm(direction) if on else np.zeros(3)


def _withdraw(world: Any, rng: np.random.Generator, state: dict) -> None:
    t0 = _when(state, rng)
    frac = float(np.clip((world.time_s - t0) / 1.0, 0.0, 1.0))
    world.giver_offset_m = np.array([0.2 * frac, 0.0, 0.0])  # away from the robot, and it stays away


def _push_back(world: Any, rng: np.random.Generator, state: dict) -> None:
    near = float(np.linalg.norm(world.tcp_pose().position_m - world.data.xpos[world.object_body])) < 0.12
    if near and "t0" not in state:
        state["t0"] = world.time_s
    if "t0" in state:
        frac = float(np.clip((world.time_s - state["t0"]) / 0.3, 0.0, 1.0))
        world.giver_offset_m = np.array([-0.05 * frac, 0.0, 0.0])  # towards the robot's base


def _never_lets_go(world: Any, rng: np.random.Generator, state: dict) -> None:
    world.giver_keeps_hold = True


def _slip(world: Any, rng: np.random.Generator, state: dict) -> None:
    if "t0" not in state and world.robot_holds_object():
        state["t0"] = world.time_s + 0.5
    body = world.object_body
    active = "t0" in state and state["t0"] <= world.time_s < state["t0"] + 0.5
    weight_n = float(world.model.body_subtreemass[body] * 9.81)
    world.data.xfrc_applied[body, :3] = (0.0, 0.0, -2.0 * weight_n) if active else (0.0, 0.0, 0.0)


FAULTS: Registry[Fault] = Registry("fault")
for _f in (
    Fault("frame-drop", "30 % of camera reads fail (SensorError)", frame=_drop),
    Fault("frame-freeze", "cameras stall for 0.5-1 s, returning the same frame", frame=_freeze),
    Fault("depth-holes", "3-6 rectangles of missing depth, 10-25 % of the image each", frame=_holes),
    Fault("frame-delay", "every frame 100-300 ms late", frame=_delay),
    Fault("missed-hand", "the hand painted out of half the colour frames", frame=_missed_hand),
    Fault("wrong-hand", "30 % of colour frames mirrored: the hand found at the wrong place", frame=_wrong_hand),
    Fault("wrong-mask", "depth misregistered against colour by 10-20 px: the object mask beside the object",
          frame=_misregistered),
    Fault("ft-bias-noise", "wrist F/T with a 3 N bias and 1 N noise, contact estimate with 1 N noise",
          wrench_bias_n=3.0, wrench_noise_n=1.0),
    Fault("planner-timeout", "half the motion-planning calls time out", planner_fail_p=0.5),
    Fault("giver-jerk", "the giver jerks the hand 5 cm for 0.4 s during the approach", world=_jerk, needs_giver=True),
    Fault("giver-withdraws", "the giver pulls the hand back 20 cm and keeps it there", world=_withdraw,
          needs_giver=True),
    Fault("giver-pushes", "the giver pushes the object 5 cm towards the robot as the hand arrives",
          world=_push_back, needs_giver=True),
    Fault("giver-holds-on", "the giver never lets go", world=_never_lets_go, needs_giver=True),
    Fault("object-slips", "the held object pulled down with twice its weight for 0.5 s", world=_slip),
):
    FAULTS.add(_f.name, _f)


class _FaultyCamera:
    def __init__(self, inner: Any, fault: Fault, rng: np.random.Generator) -> None:
        self.inner, self.fault, self.rng = inner, fault, rng
        self.state: dict[str, Any] = {}
        self.name = inner.name

    def read(self) -> RGBDFrame:
        frame = self.inner.read()
        return frame if self.fault.frame is None else self.fault.frame(frame, self.rng, self.state)

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


class FaultyRobot(PassThroughRobot):
    """A robot whose sensors and planner misbehave as `fault` says; everything else passes through."""

    def __init__(self, inner: Robot, fault: Fault, seed: int) -> None:
        super().__init__(inner)
        self.fault = fault
        self.rng = np.random.default_rng([29, seed])
        d = self.rng.normal(size=3)
        self._bias = fault.wrench_bias_n * d / np.linalg.norm(d)
        self._cameras: dict[str, _FaultyCamera] = {}

    def camera(self, name: str) -> CameraSource:
        if name not in self._cameras:
            self._cameras[name] = _FaultyCamera(self.inner.camera(name), self.fault, self.rng)
        return self._cameras[name]

    def _noise(self) -> np.ndarray:
        return self._bias + self.rng.normal(scale=self.fault.wrench_noise_n, size=3) if self.fault.wrench_noise_n else self._bias

    def raw_wrist_force_n(self) -> np.ndarray:
        return self.inner.raw_wrist_force_n() + self._noise()

    def wrist_wrench(self) -> Wrench:
        w = self.inner.wrist_wrench()
        return replace(w, force_n=w.force_n + self._noise())

    def contact_force_n(self) -> float:
        noise = self.rng.normal(scale=self.fault.wrench_noise_n) if self.fault.wrench_noise_n else 0.0
        return max(0.0, float(self.inner.contact_force_n()) + noise)

    def plan_joint_path(self, q_goal_rad: np.ndarray, *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> np.ndarray:
        if self.rng.random() < self.fault.planner_fail_p:
            raise PlanningError(f"no path within {time_budget_s:.1f} s (injected planner timeout)")
        return self.inner.plan_joint_path(q_goal_rad, time_budget_s=time_budget_s, algorithm=algorithm)


__all__ = ["FAULTS", "Fault", "FaultyRobot"]
