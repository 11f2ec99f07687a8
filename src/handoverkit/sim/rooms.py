"""Room clutter around the receiver of robot-to-human scenes: what a 2D laser at shin height sees in
a real room besides the receiver's legs.

The seed (000, III-B) found its receiver with a plain pass-through filter in a lab with nothing else
in the scanner's window. A room holds a second table (four legs), chairs (four thin legs on a ~0.4 m
square), walls, door frames (two posts), other people (two legs each) and objects standing between
the scanner and the receiver (a bin) that hide part of the receiver's legs. `random_room` draws such
a room around a given receiver; `add_room` adds its bodies to a scene spec.

Every geom is static, in group 0 (where the laser looks, see LaserScannerConfig.geomgroup) and named
"room/...". Furniture, walls, doors and bystanders keep `ROOM_CLEARANCE_M` from the robot base, out of
the arm's way; bins are lower than the robot's table top and only have to stay off the table.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.sim.receiver import ReceiverConfig, add_receiver

ROOM_CLEARANCE_M = 1.2  # furniture, walls and bystanders keep this far from the robot base (world origin)
ROBOT_TABLE_MAX_X_M = 0.4  # front edge of the robot's table (sim.scene: centre x 0.1, half length 0.3)
ROBOT_TABLE_HALF_Y_M = 0.45
SCANNER_XY_M = (0.45, 0.0)  # sim.world.LASER_POSITION_M; where occluders are placed in front of
KINDS = ("table", "chair", "wall", "door", "person", "occluder")
XY = tuple[float, float]
T = TypeVar("T")
_WOOD = (0.55, 0.42, 0.3, 1.0)
_GREY = (0.7, 0.7, 0.72, 1.0)
_BIN = (0.25, 0.45, 0.3, 1.0)


def _xy(name: str, v: Sequence[float]) -> XY:
    p = np.asarray(v, dtype=float)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"{name} must be two finite numbers (x, y), got {v!r}")
    return float(p[0]), float(p[1])


def _in(name: str, v: float, lo: float, hi: float) -> None:
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ConfigError(f"{name} must be in [{lo}, {hi}], got {v!r}")


def _rot(yaw: float) -> NDArray[np.float64]:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _clear(what: str, points: NDArray[np.float64]) -> None:
    d = float(np.min(np.linalg.norm(points, axis=1)))
    if d < ROOM_CLEARANCE_M - 1e-9:
        raise ConfigError(f"{what} comes {d:.2f} m from the robot base; room clutter keeps "
                          f"{ROOM_CLEARANCE_M} m away, out of the arm's way")


@dataclass(frozen=True, kw_only=True)
class TableConfig:
    """A four-legged table; legs at the corners of a length x depth rectangle (leg centres)."""

    center_m: XY
    yaw_rad: float = 0.0
    size_m: XY = (1.2, 0.7)  # leg-centre rectangle along the table's x and y
    leg_width_m: float = 0.05  # side of a square leg, or diameter of a round one
    round_legs: bool = False
    height_m: float = 0.74

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _xy("table center_m", self.center_m))
        object.__setattr__(self, "size_m", _xy("table size_m", self.size_m))
        _in("table yaw_rad", self.yaw_rad, -10.0, 10.0)
        _in("table size_m[0]", self.size_m[0], 0.3, 2.5)
        _in("table size_m[1]", self.size_m[1], 0.3, 1.5)
        _in("table leg_width_m", self.leg_width_m, 0.02, 0.12)
        _in("table height_m", self.height_m, 0.4, 1.2)
        _clear("a table", self.leg_centers_m())

    def leg_centers_m(self) -> NDArray[np.float64]:
        hx, hy = self.size_m[0] / 2, self.size_m[1] / 2
        corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return corners @ _rot(self.yaw_rad).T + np.array(self.center_m)


@dataclass(frozen=True, kw_only=True)
class ChairConfig:
    """A chair: four thin round legs on a square, a seat and a backrest."""

    center_m: XY
    yaw_rad: float = 0.0
    side_m: float = 0.4  # leg-centre square
    leg_radius_m: float = 0.015
    seat_height_m: float = 0.45

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _xy("chair center_m", self.center_m))
        _in("chair yaw_rad", self.yaw_rad, -10.0, 10.0)
        _in("chair side_m", self.side_m, 0.3, 0.6)
        _in("chair leg_radius_m", self.leg_radius_m, 0.008, 0.03)
        _in("chair seat_height_m", self.seat_height_m, 0.35, 0.6)
        _clear("a chair", self.leg_centers_m())

    def leg_centers_m(self) -> NDArray[np.float64]:
        h = self.side_m / 2
        corners = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
        return corners @ _rot(self.yaw_rad).T + np.array(self.center_m)


@dataclass(frozen=True, kw_only=True)
class WallConfig:
    """A straight wall from `start_m` to `end_m` (its centre line), full room height."""

    start_m: XY
    end_m: XY
    thickness_m: float = 0.1
    height_m: float = 2.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_m", _xy("wall start_m", self.start_m))
        object.__setattr__(self, "end_m", _xy("wall end_m", self.end_m))
        _in("wall thickness_m", self.thickness_m, 0.02, 0.5)
        _in("wall height_m", self.height_m, 0.5, 4.0)
        a, b = np.array(self.start_m), np.array(self.end_m)
        if np.linalg.norm(b - a) < 0.1:
            raise ConfigError(f"a wall must be at least 0.1 m long, got {np.linalg.norm(b - a):.3f} m")
        # Nearest point of the segment to the base, less half the thickness.
        t = float(np.clip(-a @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0))
        near = a + t * (b - a)
        dist = max(float(np.linalg.norm(near)), 1e-9)
        _clear("a wall", (near * (1 - self.thickness_m / 2 / dist))[None])


@dataclass(frozen=True, kw_only=True)
class DoorFrameConfig:
    """A free-standing door frame: two posts `width_m` apart (clear opening) and a lintel."""

    center_m: XY
    yaw_rad: float = 0.0  # the opening runs along the frame's y axis
    width_m: float = 0.9
    post_width_m: float = 0.08  # along the opening
    post_depth_m: float = 0.12  # through the opening
    height_m: float = 2.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _xy("door center_m", self.center_m))
        _in("door yaw_rad", self.yaw_rad, -10.0, 10.0)
        _in("door width_m", self.width_m, 0.6, 1.5)
        _in("door post_width_m", self.post_width_m, 0.03, 0.2)
        _in("door post_depth_m", self.post_depth_m, 0.03, 0.3)
        _in("door height_m", self.height_m, 1.8, 2.6)
        _clear("a door frame", self.post_centers_m())

    def post_centers_m(self) -> NDArray[np.float64]:
        h = (self.width_m + self.post_width_m) / 2
        return np.array([[0.0, h], [0.0, -h]]) @ _rot(self.yaw_rad).T + np.array(self.center_m)


@dataclass(frozen=True, kw_only=True)
class BinConfig:
    """A round bin (waste bin, bucket): the occluder between the scanner and the receiver's legs."""

    center_m: XY
    radius_m: float = 0.15
    height_m: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _xy("bin center_m", self.center_m))
        _in("bin radius_m", self.radius_m, 0.05, 0.35)
        # Below the robot's table top (0.75 m), so it never stands in the arm's way.
        _in("bin height_m", self.height_m, 0.31, 0.7)
        x, y = self.center_m
        if x - self.radius_m < ROBOT_TABLE_MAX_X_M and abs(y) - self.radius_m < ROBOT_TABLE_HALF_Y_M:
            raise ConfigError(f"a bin at {self.center_m} overlaps the robot's table; place it at x > "
                              f"{ROBOT_TABLE_MAX_X_M} + radius or beside the table")


@dataclass(frozen=True, kw_only=True)
class RoomConfig:
    """Everything in the room besides the robot, its table and the receiver; empty tuples by default."""

    tables: tuple[TableConfig, ...] = ()
    chairs: tuple[ChairConfig, ...] = ()
    walls: tuple[WallConfig, ...] = ()
    doors: tuple[DoorFrameConfig, ...] = ()
    people: tuple[ReceiverConfig, ...] = ()  # bystanders: standing people who are not the receiver
    bins: tuple[BinConfig, ...] = ()

    def __post_init__(self) -> None:
        for name, cls in (("tables", TableConfig), ("chairs", ChairConfig), ("walls", WallConfig),
                          ("doors", DoorFrameConfig), ("people", ReceiverConfig), ("bins", BinConfig)):
            items = tuple(getattr(self, name))
            if not all(isinstance(i, cls) for i in items):
                raise ConfigError(f"RoomConfig.{name} must hold {cls.__name__} values only")
            object.__setattr__(self, name, items)
        for p in self.people:
            _clear("a bystander", np.array([p.position_m]))

    @property
    def kinds(self) -> tuple[str, ...]:
        """The clutter kinds present, in KINDS order."""
        have = dict(table=self.tables, chair=self.chairs, wall=self.walls, door=self.doors, person=self.people,
                    occluder=self.bins)
        return tuple(k for k in KINDS if have[k])


def add_room(spec: mujoco.MjSpec, room: RoomConfig, *, prefix: str = "room/") -> None:
    """Add the room's static bodies to `spec` (group-0 geoms, named f"{prefix}...")."""
    box, cyl = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER

    def body(name: str, xy: Sequence[float], yaw: float) -> mujoco.MjsBody:
        q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        return spec.worldbody.add_body(name=f"{prefix}{name}", pos=[float(xy[0]), float(xy[1]), 0.0], quat=q)

    for i, t in enumerate(room.tables):
        b = body(f"table{i}", t.center_m, t.yaw_rad)
        hx, hy, w = t.size_m[0] / 2, t.size_m[1] / 2, t.leg_width_m
        top = 0.03
        b.add_geom(name=f"{prefix}table{i}/top", type=box, size=[hx + w, hy + w, top / 2],
                   pos=[0, 0, t.height_m - top / 2], rgba=list(_WOOD), group=0)
        leg_h = (t.height_m - top) / 2
        for k, (x, y) in enumerate(((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))):
            kw = dict(type=cyl, size=[w / 2, leg_h, 0]) if t.round_legs else dict(type=box, size=[w / 2, w / 2, leg_h])
            b.add_geom(name=f"{prefix}table{i}/leg{k}", pos=[x, y, leg_h], rgba=list(_WOOD), group=0, **kw)
    for i, c in enumerate(room.chairs):
        b = body(f"chair{i}", c.center_m, c.yaw_rad)
        h, r, z = c.side_m / 2, c.leg_radius_m, c.seat_height_m
        for k, (x, y) in enumerate(((h, h), (-h, h), (-h, -h), (h, -h))):
            b.add_geom(name=f"{prefix}chair{i}/leg{k}", type=cyl, size=[r, z / 2, 0], pos=[x, y, z / 2],
                       rgba=list(_GREY), group=0)
        b.add_geom(name=f"{prefix}chair{i}/seat", type=box, size=[h + r, h + r, 0.02], pos=[0, 0, z],
                   rgba=list(_WOOD), group=0)
        b.add_geom(name=f"{prefix}chair{i}/back", type=box, size=[0.015, h + r, 0.2], pos=[-h, 0, z + 0.22],
                   rgba=list(_WOOD), group=0)
    for i, wl in enumerate(room.walls):
        a, e = np.array(wl.start_m), np.array(wl.end_m)
        mid, d = (a + e) / 2, e - a
        b = body(f"wall{i}", mid, math.atan2(d[1], d[0]))
        b.add_geom(name=f"{prefix}wall{i}", type=box, size=[np.linalg.norm(d) / 2, wl.thickness_m / 2, wl.height_m / 2],
                   pos=[0, 0, wl.height_m / 2], rgba=[0.85, 0.85, 0.8, 1.0], group=0)
    for i, dr in enumerate(room.doors):
        b = body(f"door{i}", dr.center_m, dr.yaw_rad)
        h = (dr.width_m + dr.post_width_m) / 2
        for k, y in enumerate((h, -h)):
            b.add_geom(name=f"{prefix}door{i}/post{k}", type=box,
                       size=[dr.post_depth_m / 2, dr.post_width_m / 2, dr.height_m / 2], pos=[0, y, dr.height_m / 2],
                       rgba=list(_WOOD), group=0)
        b.add_geom(name=f"{prefix}door{i}/lintel", type=box, size=[dr.post_depth_m / 2, h + dr.post_width_m / 2, 0.05],
                   pos=[0, 0, dr.height_m + 0.05], rgba=list(_WOOD), group=0)
    for i, bn in enumerate(room.bins):
        b = body(f"bin{i}", bn.center_m, 0.0)
        b.add_geom(name=f"{prefix}bin{i}", type=cyl, size=[bn.radius_m, bn.height_m / 2, 0], pos=[0, 0, bn.height_m / 2],
                   rgba=list(_BIN), group=0)
    for i, p in enumerate(room.people):
        add_receiver(spec, p, prefix=f"{prefix}person{i}/")



def _polar(rng: np.random.Generator, range_m: tuple[float, float], bearing_deg: float) -> NDArray[np.float64]:
    """A point at a random range and bearing from the scanner."""
    r = rng.uniform(*range_m)
    b = math.radians(rng.uniform(-bearing_deg, bearing_deg))
    return np.array(SCANNER_XY_M) + r * np.array([math.cos(b), math.sin(b)])


def _first(make: Callable[[], T | None], tries: int = 60) -> T | None:
    """The first draw of `make()` that is a valid config, or None: rejection sampling."""
    for _ in range(tries):
        try:
            item = make()
        except ConfigError:
            continue
        if item is not None:
            return item
    return None


def _receiver_legs_m(receiver: ReceiverConfig) -> NDArray[np.float64]:
    T = receiver.T_world_person
    y = 0.052 * receiver.height_m  # as sim.receiver.add_receiver places the legs
    return np.array([T.rotation[:2, :2] @ [0.0, s * y] for s in (1.0, -1.0)]) + np.array(receiver.position_m)


def random_room(rng: np.random.Generator, receiver: ReceiverConfig,
                kinds: Sequence[str] | None = None) -> RoomConfig:
    """A cluttered room around `receiver`, seen by the scanner at SCANNER_XY_M.

    `kinds` names the clutter to include (a subset of KINDS); None includes each kind with
    probability 1/2. A kind that finds no valid place (rejection sampling) is left out; read
    `RoomConfig.kinds` for what the room holds. Bystanders stand at least 0.6 m farther from the
    scanner than the receiver: the receiver is the person within the robot's reach.
    """
    chosen = [k for k in KINDS if rng.random() < 0.5] if kinds is None else list(kinds)
    bad = sorted(set(chosen) - set(KINDS))
    if bad:
        raise ConfigError(f"unknown clutter kinds {bad}; accepted: {', '.join(KINDS)}")
    s = np.array(SCANNER_XY_M)
    p = np.array(receiver.position_m)
    rr = float(np.linalg.norm(p - s))
    u = (p - s) / max(rr, 1e-9)
    legs = _receiver_legs_m(receiver)

    def away(q: NDArray[np.float64], d: float) -> bool:
        return float(np.min(np.linalg.norm(legs - q, axis=1))) >= d

    def table() -> TableConfig | None:
        t = TableConfig(center_m=tuple(_polar(rng, (rr - 0.2, rr + 1.6), 60.0)), yaw_rad=rng.uniform(-math.pi, math.pi),
                        size_m=(rng.uniform(0.6, 1.6), rng.uniform(0.5, 0.9)), leg_width_m=rng.uniform(0.04, 0.08),
                        round_legs=bool(rng.random() < 0.5), height_m=rng.uniform(0.7, 0.76))
        # The receiver stands clear of the table's footprint (0.3 m around its legs' rectangle).
        local = _rot(t.yaw_rad).T @ (p - np.array(t.center_m))
        inside = abs(local[0]) < t.size_m[0] / 2 + 0.3 and abs(local[1]) < t.size_m[1] / 2 + 0.3
        return None if inside else t

    def chair() -> ChairConfig | None:
        b = rng.uniform(-math.pi, math.pi)
        c = p + rng.uniform(0.55, 1.0) * np.array([math.cos(b), math.sin(b)])
        ch = ChairConfig(center_m=tuple(c), yaw_rad=rng.uniform(-math.pi, math.pi), side_m=rng.uniform(0.36, 0.45),
                         leg_radius_m=rng.uniform(0.01, 0.02), seat_height_m=rng.uniform(0.42, 0.48))
        return ch if all(away(q, 0.2) for q in ch.leg_centers_m()) else None

    def walls() -> tuple[WallConfig, ...]:
        out = []
        back = rr + rng.uniform(0.45, 1.5)
        n = np.array([-u[1], u[0]])
        half = rng.uniform(1.5, 3.0)
        mid = s + back * u
        w = _first(lambda: WallConfig(start_m=tuple(mid - half * n), end_m=tuple(mid + half * n)))
        if w is not None:
            out.append(w)
        if rng.random() < 0.5:
            side = float(rng.choice([-1.0, 1.0]))
            y = side * max(rng.uniform(1.3, 2.2), abs(p[1]) + 0.5)
            out.append(WallConfig(start_m=(0.5, y), end_m=(0.5 + rng.uniform(2.0, 3.5), y)))
        return tuple(out)

    def door() -> DoorFrameConfig | None:
        c = _polar(rng, (rr + 0.3, rr + 1.5), 55.0)
        view = math.atan2(c[1] - s[1], c[0] - s[0])
        d = DoorFrameConfig(center_m=tuple(c), yaw_rad=view + rng.uniform(-0.7, 0.7), width_m=rng.uniform(0.8, 1.0),
                            post_width_m=rng.uniform(0.05, 0.1), post_depth_m=rng.uniform(0.08, 0.15))
        return d if all(away(q, 0.5) for q in d.post_centers_m()) else None

    def person() -> ReceiverConfig | None:
        q = _polar(rng, (rr + 0.6, min(rr + 1.6, 2.4)), 60.0)
        if not away(q, 0.8):
            return None
        cfg = ReceiverConfig(position_m=tuple(q), yaw_rad=rng.uniform(-math.pi, math.pi),
                             height_m=rng.uniform(1.5, 1.95))
        _clear("a bystander", q[None])
        return cfg

    def occluder() -> BinConfig | None:
        # Hides one leg, mostly or wholly, and leaves at least half of the other in view: partial
        # occlusion of the receiver. (A bin that hides both legs leaves nothing to find.)
        i = int(rng.integers(2))
        leg, other = legs[i], legs[1 - i]
        d = float(np.linalg.norm(leg - s))
        v = (leg - s) / d
        r = rng.uniform(0.11, 0.18)  # a waste bin or bucket; a leg-sized cylinder would be a leg to a laser
        w = leg - other
        away_dir = np.array([-v[1], v[0]]) * (1.0 if v[0] * w[1] - v[1] * w[0] >= 0 else -1.0)
        c = s + rng.uniform(0.35, 0.7) * d * v + rng.uniform(-0.3, 0.8) * r * away_dir
        dc = float(np.linalg.norm(c - s))
        if dc < r + 0.15 or not away(c, r + 0.08 + 0.035 * receiver.height_m):
            return None
        shadow = math.asin(min(r / dc, 1.0))
        bearing = math.atan2(c[1] - s[1], c[0] - s[0])
        off = abs((math.atan2(other[1] - s[1], other[0] - s[0]) - bearing + math.pi) % (2 * math.pi) - math.pi)
        return BinConfig(center_m=tuple(c), radius_m=r, height_m=rng.uniform(0.35, 0.6)) if off > shadow else None

    parts: dict[str, tuple] = {}
    if "table" in chosen:
        parts["tables"] = tuple(t for t in (_first(table),) if t is not None)
    if "chair" in chosen:
        parts["chairs"] = tuple(c for c in (_first(chair) for _ in range(int(rng.integers(1, 3)))) if c is not None)
    if "wall" in chosen:
        parts["walls"] = walls()
    if "door" in chosen:
        parts["doors"] = tuple(d for d in (_first(door),) if d is not None)
    if "person" in chosen:
        parts["people"] = tuple(q for q in (_first(person),) if q is not None)
    if "occluder" in chosen:
        parts["bins"] = tuple(b for b in (_first(occluder),) if b is not None)
    return RoomConfig(**parts)


__all__ = ["KINDS", "ROOM_CLEARANCE_M", "BinConfig", "ChairConfig", "DoorFrameConfig", "RoomConfig", "TableConfig",
           "WallConfig", "add_room", "random_room"]
