"""The benchmark's fixed, versioned suites of scenes (objects x holds x giver poses, both directions).

A suite is a list of `BenchScene`s, each a scene config under a stable key. A pipeline runs on the
scenes whose end-effector is of its kind and whose direction (human-to-robot: a giver;
robot-to-human: a receiver) is its own, so every pipeline of one kind is measured on the same
scenes and seeds. The scenes of a version never change: a change is a new version, and a results
file from another version is refused rather than mixed in.
"""
from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import cast

from handoverkit.core.registry import Registry
from handoverkit.sim.config import GiverConfig, MotionConfig, MotionKind, Presentation, SceneConfig
from handoverkit.sim.receiver import ReceiverConfig
from handoverkit.sim.scenes import compose

SUITE_VERSION = "1"
# v2's seeds: those of each v1 scene whose offer holds 2 s with nobody taking it (bench/offers.py),
# written by scripts/check_offers.py --write.
OFFERS_FILE = Path(__file__).with_name("suite_offers.json")


@dataclass(frozen=True)
class BenchScene:
    key: str  # "family/object/hold/pose": stable across runs, the results' scene name
    family: str  # which end-effector's scenes (parallel-jaw, soft, dexterous, robot-to-human)
    config: SceneConfig
    seeds: tuple[int, ...] | None = None  # the seeds this scene runs with; None: 0, 1, ... as asked


@dataclass(frozen=True)
class Family:
    base: str  # the registered scene the family's scenes are made from (arm, effector, cameras)
    objects: tuple[str, ...]
    holds: tuple[str, ...]  # empty: robot-to-human (no giver)


# The giver's poses of HandoverSim-like suites: still in front, at the side, a tilted hand, a hand
# that drifts, and one that moves during the approach.
def _frontal(g: GiverConfig) -> GiverConfig:
    return g


def _lateral(g: GiverConfig) -> GiverConfig:
    x, _, z = g.object_position_m
    return replace(g, presentation=Presentation.LATERAL, object_position_m=(x - 0.1, 0.25, z))


def _tilted(g: GiverConfig) -> GiverConfig:
    return replace(g, pitch_deg=15.0, roll_deg=-20.0)


def _drifting(g: GiverConfig) -> GiverConfig:
    return replace(g, motion=MotionConfig(kind=MotionKind.DRIFT, speed_mps=0.01, direction=(1.0, 0.5, 0.0)))


def _moving(g: GiverConfig) -> GiverConfig:
    return replace(g, motion=MotionConfig(kind=MotionKind.TRAJECTORY, amplitude_m=0.03, period_s=6.0))


POSES: dict[str, Callable[[GiverConfig], GiverConfig]] = {
    "frontal": _frontal, "lateral": _lateral, "tilted": _tilted, "drifting": _drifting, "moving": _moving}
# Receivers around the robot for the robot-to-human scenes (x, y in the robot base frame, metres).
RECEIVERS: dict[str, tuple[float, float]] = {"ahead": (0.9, 0.1), "left": (0.8, 0.35), "right": (0.85, -0.2)}

# Objects the simulated giver can only offer on the open palm: its pinch and multi-finger grips
# would put the fingers inside them (sim/giver.py refuses such a scene). A person, too, puts a
# large box on the palm.
OPEN_PALM_ONLY = ("side-box-long", "side-box-flat", "side-box-tall", "side-box-thin", "side-box-wide", "side-box-slim",
                  "clamps")

FAMILIES: dict[str, Family] = {
    "parallel-jaw": Family("pinch-banana", ("banana", "marker", "box", "tennis-ball", "side-box-long"),
                           ("pinch", "multi-finger", "open-palm")),
    "soft": Family("open-palm-golf-ball", ("golf-ball", "yellow-lego", "foam-brick", "green-cup", "tennis-ball"),
                   ("open-palm",)),
    "dexterous": Family("dexterous-ur5e-tennis-ball", ("tennis-ball", "banana", "mug", "box", "bottle"),
                        ("pinch", "multi-finger")),
    "robot-to-human": Family("robot-to-human-hammer", ("hammer", "mug", "knife", "spatula", "bowl"), ()),
}


def _family_scenes(family: str, objects: int | None = None, poses: tuple[str, ...] = tuple(POSES)) -> list[BenchScene]:
    fam = FAMILIES[family]
    scenes = []
    for obj in fam.objects[:objects]:
        if not fam.holds:
            for where, xy in RECEIVERS.items():
                config = replace(compose(fam.base, object=obj), receiver=ReceiverConfig(position_m=xy))
                scenes.append(BenchScene(f"{family}/{obj}/receiver-{where}", family, config))
            continue
        for hold in fam.holds:
            if obj in OPEN_PALM_ONLY and hold != "open-palm":
                continue
            base = compose(fam.base, object=obj, hold=hold)
            for pose in poses:
                giver = POSES[pose](cast(GiverConfig, base.giver))
                scenes.append(BenchScene(f"{family}/{obj}/{hold}/{pose}", family, replace(base, giver=giver)))
    return scenes


def _full() -> list[BenchScene]:
    return [s for family in FAMILIES for s in _family_scenes(family)]


SMOKE_KEYS = ("parallel-jaw/banana/pinch/frontal", "parallel-jaw/banana/pinch/lateral", "soft/golf-ball/open-palm/frontal",
              "dexterous/tennis-ball/multi-finger/frontal", "robot-to-human/hammer/receiver-ahead")


def _smoke() -> list[BenchScene]:
    """One or two scenes per family: a few minutes for every pipeline, for tests and a first look."""
    scenes = {s.key: s for s in _full()}
    return [scenes[k] for k in SMOKE_KEYS]


@cache
def _offers() -> dict[str, list[int]]:
    return json.loads(OFFERS_FILE.read_text())["offers"]


def _checked() -> list[BenchScene]:
    """v1's scenes with the seeds whose offers hold; a scene none of whose seeds holds is left out."""
    offers = _offers()
    out = []
    for s in _full():
        if s.config.giver is None:
            out.append(s)
        elif offers.get(s.key):
            out.append(replace(s, seeds=tuple(offers[s.key])))
    return out


SUITES: Registry[Callable[[], list[BenchScene]]] = Registry("bench suite")
SUITES.add("v1", _full)
SUITES.add("v2", _checked)
SUITES.add("smoke", _smoke)


def suite_scenes(name: str) -> list[BenchScene]:
    return SUITES.get(name)()


__all__ = ["FAMILIES", "OFFERS_FILE", "OPEN_PALM_ONLY", "POSES", "RECEIVERS", "SUITES", "SUITE_VERSION", "BenchScene", "suite_scenes"]
