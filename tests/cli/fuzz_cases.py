"""Malformed inputs for every file and folder the command line reads (issue 14, section 4).

Each `Case` writes its input under a fresh folder and returns the command line to run there; the
test (tests/cli/test_fuzz_inputs.py) runs it in-process and checks the one-line error. A case is
made from a valid input with one thing broken, so the error it must report is that one thing:
`expect` are words the message has to contain (lower-cased), such as the file's name and the
field. Outputs point at files that already exist (OUT/keep.*): a failed run must leave them alone.
"""
from __future__ import annotations

import json
import math
import shutil
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

OUT = "out"  # the output folder of every case; the test puts sentinel files in it


@dataclass(frozen=True)
class Case:
    id: str
    build: Callable[[Path], list[str]]  # writes the input under the folder, returns the argv
    expect: tuple[str, ...]  # words the error line must contain (compared lower-cased)
    code: int = 2


CASES: list[Case] = []


def case(id: str, *expect: str, code: int = 2) -> Callable[[Callable[[Path], list[str]]], Callable[[Path], list[str]]]:
    def add(build: Callable[[Path], list[str]]) -> Callable[[Path], list[str]]:
        CASES.append(Case(id, build, tuple(e.lower() for e in expect), code))
        return build
    return add


def _write(path: Path, data: bytes | str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def _folder(path: Path) -> Path:
    path.mkdir(parents=True)
    return path


def _truncate(path: Path, keep: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def _npy(path: Path, value: Any) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        np.save(f, value, allow_pickle=True)
    return path


def _png(path: Path, img: np.ndarray) -> Path:
    import cv2

    path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(path), img)
    return path


def _rgb(h: int = 48, w: int = 64) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 255, (h, w, 3), dtype=np.uint8)


def _set(d: dict, dotted: str, value: Any) -> dict:
    """`d` with the field at a dotted path set (or removed, for value DELETE); lists by index."""
    *head, last = dotted.split(".")
    node: Any = d
    for k in head:
        node = node[int(k)] if isinstance(node, list) else node[k]
    key: Any = int(last) if isinstance(node, list) else last
    if value is DELETE:
        del node[key]
    else:
        node[key] = value
    return d


DELETE = object()
BAD_BYTES = {"empty": b"", "text": b"hello, not what you think\n", "binary": bytes(range(256)) * 4,
             "png-magic-only": b"\x89PNG\r\n\x1a\n"}


# ---- robot files (`robot check`) -------------------------------------------------------------
def _robot_doc() -> dict:
    from handoverkit.cli.robot_cmd import TEMPLATE

    return tomllib.loads(TEMPLATE)


def _robot(field: str, value: Any, *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        import tomli_w

        text = tomli_w.dumps(_set(_robot_doc(), field, value))
        return ["robot", "check", str(_write(tmp / "robot.toml", text)), "--timeout-s", "1"]
    case(f"robot-{field}={'missing' if value is DELETE else value!r}", "robot.toml", *expect)(build)


for _field, _value, _why in [
    ("backend", 3, "expected a string"), ("backend", "kuka", "accepted"), ("backend", "", "non-empty"),
    ("backend", DELETE, "required"), ("address", "localhost:80", "ip"), ("address", 172, "string"),
    ("address", "999.1.1.1", "ip"), ("control_period_s", math.nan, "finite"), ("control_period_s", -0.01, "in (0"),
    ("control_period_s", 1e308, "in (0"), ("control_period_s", "0.01", "number"), ("control_period_s", True, "number"),
    ("effector", "hand", "table"), ("effector.kind", "claw", "accepted"), ("effector.max_aperture_m", math.inf, "finite"),
    ("effector.max_aperture_m", 0, "in (0"), ("effector.name", DELETE, "required"), ("effector.grip", 1, "unknown key"),
    ("cameras", {"name": "x"}, "array of tables"), ("cameras.0.serial", 12, "expected a string"),
    ("cameras.0.width", 0, "whole number"), ("cameras.0.width", 1.5, "whole number"),
    ("cameras.0.fps", 10**12, "whole number"), ("cameras.0.T_base_camera.position_m", [1.0, 2.0], "3 numbers"),
    ("cameras.0.T_base_camera.position_m", [1.0, math.nan, 0.0], "finite"),
    ("cameras.0.T_base_camera.quat_wxyz", [0.0, 0.0, 0.0, 0.0], "unit quaternion"),
    ("cameras.0.T_base_camera.quat_wxyz", ["1", 0, 0, 0], "4 numbers"), ("cameras.0.T_base_camera", DELETE, "required"),
    ("limits.contact_force_limit_n", 1000.0, "140"), ("limits.max_speed_mps", -1.0, "in (0"),
    ("task", DELETE, "required"), ("task.goal_position_m", "here", "3 numbers"), ("task.goal_radius_m", math.nan, "finite"),
    ("extra_key", 1, "unknown key"),
]:
    _robot(_field, _value, _why)


def _robot_bytes(name: str, data: bytes, *expect: str) -> None:
    case(f"robot-file-{name}", "robot.toml", *expect)(
        lambda tmp: ["robot", "check", str(_write(tmp / "robot.toml", data))])


_robot_bytes("empty", b"", "required")
_robot_bytes("not-toml", b"backend = \n[[[", "not valid toml")
_robot_bytes("not-utf8", b"backend = \"\xff\xfe\"", "utf-8")
_robot_bytes("truncated", b'backend = "franka"\naddress = "172.16', "not valid toml")
_robot_bytes("nan-literal", b'backend = "franka"\naddress = nan\n', "expected a string")
case("robot-file-missing", "robot.toml", "no such file")(lambda tmp: ["robot", "check", str(tmp / "robot.toml")])
case("robot-file-is-folder", "robot.toml", "folder")(
    lambda tmp: ["robot", "check", str(_folder(tmp / "robot.toml"))])


# ---- recorded RGB-D folders (`perceive --recorded`) ------------------------------------------
def _recorded(tmp: Path) -> Path:
    from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
    from handoverkit.core.geometry import Pose
    from handoverkit.sensors.recorded import write_recorded_frame

    folder = tmp / "rec"
    frame = RGBDFrame(rgb=_rgb(), depth_m=np.full((48, 64), 0.6, np.float32),
                      intrinsics=CameraIntrinsics(width_px=64, height_px=48, fx_px=60.0, fy_px=60.0, cx_px=32.0, cy_px=24.0),
                      T_world_camera=Pose(position_m=(0.0, 0.0, 1.0)), timestamp_s=0.0, camera_name="front")
    write_recorded_frame(folder, frame, 0)
    return folder


def _perceive(folder: Path, *extra: str) -> list[str]:
    return ["perceive", "--recorded", str(folder), "--out", str(folder.parent / OUT), *extra]


def _rec_json(name: str, field: str, value: Any, *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        folder = _recorded(tmp)
        path = folder / "frame_000000_camera.json"
        path.write_text(json.dumps(_set(json.loads(path.read_text()), field, value)))
        return _perceive(folder)
    case(f"recorded-json-{name}", "frame_000000_camera.json", *expect)(build)


for _name, _field, _value, _why in [
    ("format", "format", "other", "format"), ("version", "version", 2, "version"),
    ("no-intrinsics", "intrinsics", DELETE, "intrinsics"), ("no-fx", "intrinsics.fx_px", DELETE, "fx_px"),
    ("width-text", "intrinsics.width_px", "wide", "width_px"), ("fx-nan", "intrinsics.fx_px", math.nan, "focal"),
    ("fx-negative", "intrinsics.fx_px", -60.0, "focal"), ("cx-inf", "intrinsics.cx_px", math.inf, "principal"),
    ("width-huge", "intrinsics.width_px", 10**12, "intrinsics"), ("width-list", "intrinsics.width_px", [64], "width_px"),
    ("position-short", "T_world_camera.position_m", [0.0, 1.0], "position_m"),
    ("position-nan", "T_world_camera.position_m", [0.0, math.nan, 1.0], "position_m"),
    ("quat-zero", "T_world_camera.quat_wxyz", [0, 0, 0, 0], "quat_wxyz"),
    ("quat-text", "T_world_camera.quat_wxyz", "identity", "quat_wxyz"),
    ("pose-missing", "T_world_camera", DELETE, "t_world_camera"),
    ("scale-zero", "depth_scale_m", 0, "depth_scale_m"), ("scale-text", "depth_scale_m", "mm", "depth_scale_m"),
    ("scale-nan", "depth_scale_m", math.nan, "depth_scale_m"), ("scale-wrong-unit", "depth_scale_m", 1.0, "depth_scale_m"),
    ("timestamp-text", "timestamp_s", "noon", "timestamp_s"), ("timestamp-nan", "timestamp_s", math.nan, "timestamp_s"),
    ("camera-name-number", "camera_name", 7, "camera_name"),
]:
    _rec_json(_name, _field, _value, _why)


def _rec_file(name: str, which: str, mutate: Callable[[Path], Any], *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        folder = _recorded(tmp)
        mutate(folder / f"frame_000000_{which}")
        return _perceive(folder)
    case(f"recorded-{name}", f"frame_000000_{which}", *expect)(build)


def _replace(data: bytes) -> Callable[[Path], Any]:
    return lambda p: _write(p, data)


def _replace_dir(p: Path) -> None:
    p.unlink()
    p.mkdir()


_rec_file("json-truncated", "camera.json", _truncate, "json")
_rec_file("json-empty", "camera.json", _replace(b""), "json")
_rec_file("json-list", "camera.json", _replace(b"[1, 2]"), "format")
_rec_file("json-binary", "camera.json", _replace(BAD_BYTES["binary"]), "json")
_rec_file("json-is-folder", "camera.json", _replace_dir, "camera.json")
_rec_file("color-truncated", "color.png", _truncate, "color.png")
_rec_file("color-empty", "color.png", _replace(b""), "color.png")
_rec_file("color-text", "color.png", _replace(BAD_BYTES["text"]), "color.png")
_rec_file("color-missing", "color.png", lambda p: p.unlink(), "missing")
_rec_file("color-is-folder", "color.png", _replace_dir, "color.png")
_rec_file("color-16bit", "color.png", lambda p: _png(p, _rgb().astype(np.uint16) * 200), "8-bit")
_rec_file("color-gray", "color.png", lambda p: _png(p, _rgb()[..., 0]), "8-bit")
_rec_file("color-other-size", "color.png", lambda p: _png(p, _rgb(24, 32)), "colour")
_rec_file("depth-truncated", "depth.png", _truncate, "depth.png")
_rec_file("depth-8bit", "depth.png", lambda p: _png(p, np.full((48, 64), 60, np.uint8)), "16-bit")
_rec_file("depth-rgb", "depth.png", lambda p: _png(p, _rgb().astype(np.uint16)), "16-bit")
_rec_file("depth-missing", "depth.png", lambda p: p.unlink(), "missing")
case("recorded-folder-missing", "does not exist")(lambda tmp: _perceive(tmp / "nope"))
case("recorded-folder-empty", "no recorded frames")(lambda tmp: _perceive(_folder(tmp / "rec")))
case("recorded-folder-is-file", "does not exist")(lambda tmp: _perceive(_write(tmp / "rec", b"x")))
case("recorded-index-absent", "frame 7", "frames 0")(lambda tmp: _perceive(_recorded(tmp), "--index", "7"))
case("recorded-index-negative", "frame -1")(lambda tmp: _perceive(_recorded(tmp), "--index", "-1"))


# ---- robot recordings (`replay`) -------------------------------------------------------------
def _recording(tmp: Path, meta_edit: Callable[[dict], Any] | None = None,
               periods_edit: Callable[[dict], Any] | None = None) -> Path:
    """A complete handoverkit-robot-recording/1 folder of 3 periods, no frames, soft-open-palm."""
    folder = tmp / "recording"
    (folder / "frames").mkdir(parents=True)
    n = 3
    meta = {"format": "handoverkit-robot-recording/1", "name": "sim-panda", "control_period_s": 0.01,
            "effector": {"name": "soft-hand", "kind": "soft", "max_aperture_m": 0.12, "closing_reach_m": 0.02},
            "cameras": ["front"], "home_joints_rad": [0.0] * 7, "joint_limits_rad": [[-3.0] * 7, [3.0] * 7],
            "frames": [], "ik": [], "paths": [], "has_laser": False, "base_pose": [0, 0, 0, 1, 0, 0, 0], "trace": [],
            "policy": "soft-open-palm", "overrides": [], "status": "timeout",
            "task": {"goal_position_m": [0.4, 0.3, 0.3], "goal_radius_m": 0.05, "contact_force_limit_n": 140.0}}
    periods = {"t": np.arange(n) * 0.01, "q": np.zeros((n, 7)), "tool": np.tile([0.4, 0, 0.4, 1, 0, 0, 0], (n, 1)),
               "force_raw": np.zeros((n, 3)), "torque": np.zeros((n, 3)), "contact": np.zeros(n),
               "eff": np.tile([0.0, 0.0, np.nan], (n, 1)), "joint_closures": np.zeros((n, 2)), "hand_q": np.zeros((n, 0))}
    if meta_edit is not None:
        meta_edit(meta)
    if periods_edit is not None:
        periods_edit(periods)
    (folder / "robot.json").write_text(json.dumps(meta))
    np.savez_compressed(folder / "periods.npz", **periods)
    return folder


def _replay(name: str, *expect: str, meta: Callable[[dict], Any] | None = None,
            periods: Callable[[dict], Any] | None = None, after: Callable[[Path], Any] | None = None) -> None:
    def build(tmp: Path) -> list[str]:
        folder = _recording(tmp, meta, periods)
        if after is not None:
            after(folder)
        return ["replay", str(folder)]
    case(f"replay-{name}", *expect)(build)


def _meta(field: str, value: Any) -> Callable[[dict], Any]:
    return lambda m: _set(m, field, value)


def _periods(key: str, value: Any) -> Callable[[dict], Any]:
    return lambda p: p.pop(key) if value is DELETE else p.__setitem__(key, value)


for _field, _value, _why in [
    ("format", "handoverkit-robot-recording/9", "format"), ("name", 5, "name"), ("name", DELETE, "name"),
    ("control_period_s", "fast", "control_period_s"), ("control_period_s", -1, "control_period_s"),
    ("control_period_s", math.nan, "control_period_s"), ("effector", DELETE, "effector"),
    ("effector", "soft-hand", "effector"), ("effector.kind", "claw", "kind"),
    ("effector.max_aperture_m", "wide", "max_aperture_m"), ("cameras", "front", "cameras"),
    ("cameras", [1, 2], "cameras"), ("home_joints_rad", [0.0] * 6, "home_joints_rad"),
    ("home_joints_rad", "zero", "home_joints_rad"), ("joint_limits_rad", [[-3.0] * 7], "joint_limits_rad"),
    ("joint_limits_rad", [[-3.0] * 7, [math.nan] * 7], "joint_limits_rad"), ("frames", {"a": 1}, "frames"),
    ("frames", [{"camera": "front"}], "frames[0]"), ("frames", [{"camera": "front", "file": "00000_front.npz"}], "00000_front.npz"),
    ("frames", [{"camera": "side", "file": "x.npz"}], "side"), ("ik", [{"pose": [0] * 7}], "ik[0]"), ("ik", 3, "ik"),
    ("ik", [{"pose": [0] * 6, "seed": [0] * 7, "q": [0] * 7, "pos_err": 0, "rot_err": 0, "converged": True}], "ik[0]"),
    ("ik", [{"pose": [0] * 7, "seed": [0] * 7, "q": ["a"] * 7, "pos_err": 0, "rot_err": 0, "converged": True}], "ik[0]"),
    ("ik", [{"pose": [0] * 7, "seed": [0] * 7, "q": [0] * 7, "pos_err": math.nan, "rot_err": 0, "converged": 1}], "ik[0]"),
    ("paths", [{"goal": [0] * 7, "path": [[0] * 7, "x"]}], "paths[0]"),
    ("paths", [{"goal": [0] * 7}], "paths[0]"), ("base_pose", [0, 0, 0], "base_pose"),
    ("base_pose", [0, 0, 0, 0, 0, 0, 0], "base_pose"), ("has_laser", "yes", "has_laser"), ("trace", {}, "trace"),
    ("policy", "magic", "unknown policy"), ("policy", DELETE, "no policy or task"), ("policy", 3, "policy"),
    ("policy", "oracle-parallel-jaw", "ground truth"),
    ("task", DELETE, "no policy or task"), ("task", [1, 2], "task"), ("task.goal_radius_m", "far", "goal_radius_m"),
    ("task.goal_position_m", [0, 0], "goal_position_m"), ("task.speed", 1, "speed"),
    ("task.contact_force_limit_n", DELETE, "contact_force_limit_n"), ("overrides", "force=1", "overrides"),
    ("overrides", ["no_such_field=1"], "no_such_field"),
]:
    _replay(f"meta-{_field}={'missing' if _value is DELETE else _value!r}"[:80], "robot.json" if _why not in
            ("unknown policy", "ground truth", "no_such_field", "no policy or task") else _why, _why, meta=_meta(_field, _value))

for _key, _value, _why in [
    ("t", DELETE, "'t'"), ("q", DELETE, "'q'"), ("q", np.zeros((3, 6)), "q"), ("q", np.full((3, 7), np.nan), "q"),
    ("tool", np.zeros((3, 6)), "tool"), ("t", np.zeros((3, 2)), "t"), ("t", np.array([]), "t"),
    ("contact", np.array(["a", "b", "c"]), "contact"), ("force_raw", np.zeros((2, 3)), "force_raw"),
    ("eff", np.full((3, 3), np.inf), "eff"), ("hand_q", np.zeros(3), "hand_q"),
]:
    _replay(f"periods-{_key}-{'missing' if _value is DELETE else np.shape(_value)}", "periods.npz", _why,
            periods=_periods(_key, _value))

_replay("json-truncated", "robot.json", after=lambda f: _truncate(f / "robot.json"))
_replay("json-empty", "robot.json", after=lambda f: _write(f / "robot.json", b""))
_replay("json-list", "robot.json", after=lambda f: _write(f / "robot.json", b"[]"))
_replay("json-binary", "robot.json", after=lambda f: _write(f / "robot.json", BAD_BYTES["binary"]))
_replay("periods-truncated", "periods.npz", after=lambda f: _truncate(f / "periods.npz"))
_replay("periods-text", "periods.npz", after=lambda f: _write(f / "periods.npz", BAD_BYTES["text"]))
_replay("periods-is-npy", "periods.npz", after=lambda f: _npy(f / "periods.npz", np.zeros(3)))
_replay("periods-pickled", "periods.npz", after=lambda f: _npy(f / "periods.npz", np.array([{"t": 1}], dtype=object)))
_replay("no-periods", "periods.npz", after=lambda f: (f / "periods.npz").unlink())
_replay("robot-json-folder", "robot.json", after=lambda f: ((f / "robot.json").unlink(), (f / "robot.json").mkdir()))
case("replay-folder-missing", "nope", "robot.json")(lambda tmp: ["replay", str(tmp / "nope")])
case("replay-folder-empty", "robot.json")(lambda tmp: ["replay", str(_folder(tmp / "e"))])


# ---- observation folders (`orientation learn`) -----------------------------------------------
def _learn(tmp: Path, files: dict[str, Any]) -> list[str]:
    obs = tmp / "obs"
    obs.mkdir()
    for rel, value in files.items():
        p = obs / rel
        if value is None:
            p.mkdir(parents=True, exist_ok=True)
        elif isinstance(value, bytes):
            _write(p, value)
        else:
            _npy(p, value)
    return ["orientation", "learn", str(obs), "--out", str(tmp / OUT / "keep.json"), "--restarts", "2"]


def _obs(name: str, value: Any, *expect: str) -> None:
    case(f"observation-{name}", "a.npy", *expect)(
        lambda tmp: _learn(tmp, {"cup/good.npy": np.eye(4), "cup/a.npy": value}))


_flat = np.diag([2.0, 1.0, 0.0, 1.0])  # scale alone is accepted (the nearest rotation); a collapse is not
_mirror = np.diag([1.0, 1.0, -1.0, 1.0])
_bottom = np.eye(4)
_bottom[3, 0] = 1
for _name, _value, _why in [
    ("3x3", np.eye(3), "4 x 4"), ("16", np.arange(16.0), "4 x 4"), ("4x4x1", np.eye(4)[..., None], "4 x 4"),
    ("scalar", np.float64(1.0), "4 x 4"), ("empty", np.zeros((0, 4)), "4 x 4"), ("strings", np.full((4, 4), "a"), "real"),
    ("complex", np.eye(4) + 0j, "real"), ("bool", np.eye(4, dtype=bool), "real"), ("nan", np.full((4, 4), np.nan), "non-finite"),
    ("inf", np.where(np.eye(4) > 0, np.inf, 0.0), "non-finite"), ("huge", np.eye(4) * 1e308, "bottom row"),
    ("huge-rotation", np.diag([1e308, -1e308, 1e308, 1.0]), "rotation"), ("flat", _flat, "rotation"),
    ("mirror", _mirror, "rotation"), ("bottom-row", _bottom, "bottom row"),
    ("object", np.array([np.eye(4)], dtype=object), "npy"),
]:
    _obs(_name, _value, _why)
for _name, _data in BAD_BYTES.items():
    case(f"observation-bytes-{_name}", "a.npy", "npy")(
        lambda tmp, d=_data: _learn(tmp, {"cup/good.npy": np.eye(4), "cup/a.npy": d}))


def _truncated_npy() -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, np.eye(4))
    return buf.getvalue()[:100]


case("observation-truncated", "a.npy", "npy")(lambda tmp: _learn(tmp, {"cup/a.npy": _truncated_npy()}))


def _npz_obs(tmp: Path) -> list[str]:
    argv = _learn(tmp, {"cup": None})
    with (tmp / "obs" / "cup" / "a.npy").open("wb") as f:
        np.savez(f, T=np.eye(4))
    return argv


case("observation-npz", "a.npy", "npz")(_npz_obs)


case("observation-folder-missing", "obs", "no such folder")(
    lambda tmp: ["orientation", "learn", str(tmp / "obs"), "--out", str(tmp / OUT / "keep.json")])
case("observation-folder-is-file", "obs", "no such folder")(
    lambda tmp: ["orientation", "learn", str(_write(tmp / "obs", b"x")), "--out", str(tmp / OUT / "keep.json")])
case("observation-folder-empty", "no class folders")(lambda tmp: _learn(tmp, {}))
case("observation-only-files", "no class folders")(lambda tmp: _learn(tmp, {"a.npy": np.eye(4)}))
case("observation-unknown-class", "toaster", "unknown class")(lambda tmp: _learn(tmp, {"toaster/a.npy": np.eye(4)}))
case("observation-empty-class", "cup", "empty class folder")(lambda tmp: _learn(tmp, {"cup": None}))
case("observation-restarts-zero", "--restarts")(
    lambda tmp: _learn(tmp, {"cup/a.npy": np.eye(4)})[:-1] + ["0"])


# ---- images, depth and weights (`grasp predict`, `affordance segment`) ----------------------
def _images(tmp: Path) -> tuple[Path, Path]:
    rgb = _png(tmp / "rgb.png", _rgb())
    depth = _npy(tmp / "depth.npy", np.full((48, 64), 0.6, np.float32))
    return rgb, depth


def _grasp(tmp: Path, *, model: str = "fed-hanet", rgb: Path | None = None, depth: Path | None = None,
           intrinsics: str = "60,60,32,24", extra: tuple[str, ...] = ()) -> list[str]:
    r, d = _images(tmp)
    return ["grasp", "predict", model, "--rgb", str(rgb or r), "--depth", str(depth or d), "--intrinsics", intrinsics,
            "--out", str(tmp / OUT / "keep.json"), "--overlay", str(tmp / OUT / "keep.png"), *extra]


def _bad_image(tmp: Path, name: str, data: bytes | np.ndarray | None) -> Path:
    path = tmp / name
    if data is None:
        path.mkdir()
    elif isinstance(data, bytes):
        _write(path, data)
    elif path.suffix == ".npy":
        _npy(path, data)
    else:
        _png(path, data)
    return path


_IMAGE_BYTES = [(k, v) for k, v in BAD_BYTES.items()] + [("folder", None)]
for _name, _data in _IMAGE_BYTES + [("tiny", np.zeros((4, 4, 3), np.uint8))]:
    case(f"grasp-rgb-{_name}", "--rgb", "x.png")(
        lambda tmp, d=_data: _grasp(tmp, rgb=_bad_image(tmp, "x.png", d)))
for _name, _data, _why in [
    ("int", np.zeros((48, 64), np.int32), "float"), ("rgb-shaped", np.zeros((48, 64, 3), np.float32), "shape"),
    ("1d", np.zeros(48 * 64, np.float32), "shape"), ("strings", np.full((48, 64), "x"), "dtype"),
    ("object", np.array([None, 1.0], dtype=object), "npy"), ("other-aspect", np.zeros((48, 48), np.float32), "--rgb"),
    ("empty", np.zeros((0, 0), np.float32), "--depth"),
]:
    case(f"grasp-depth-{_name}", "--depth", *((_why,) if _why != "--rgb" else ("48x48",)))(
        lambda tmp, d=_data: _grasp(tmp, depth=_bad_image(tmp, "x.npy", d)))
for _name, _data in _IMAGE_BYTES + [("rgb8", _rgb())]:
    case(f"grasp-depth-png-{_name}", "--depth", "x.png")(
        lambda tmp, d=_data: _grasp(tmp, depth=_bad_image(tmp, "x.png", d)))
case("grasp-depth-npy-truncated", "--depth", "x.npy")(
    lambda tmp: _grasp(tmp, depth=_write(tmp / "x.npy", _truncated_npy())))
for _text in ("a,b,c,d", "60,60,32", "nan,60,32,24", "0,60,32,24", "60,inf,32,24", ""):
    case(f"grasp-intrinsics-{_text or 'empty'}", "--intrinsics", "fx,fy,cx,cy")(
        lambda tmp, t=_text: _grasp(tmp, intrinsics=t))
for _flag, _value in [("--depth-scale", "0"), ("--depth-scale", "nan"), ("--top-k", "0"), ("--min-separation-px", "-1")]:
    case(f"grasp-option{_flag}={_value}", _flag)(lambda tmp, f=_flag, v=_value: _grasp(tmp, extra=(f, v)))


def _weights(tmp: Path, sidecar: Any = None, weights: bytes | None = None, base: str = "fed-hanet") -> str:
    from handoverkit.learning.hanet.predict import SHIPPED_WEIGHTS, WEIGHTS_DIR

    src = WEIGHTS_DIR / SHIPPED_WEIGHTS[base]
    pt = tmp / "w" / "net.pt"
    pt.parent.mkdir()
    if weights is None:
        shutil.copyfile(src, pt)
    else:
        pt.write_bytes(weights)
    doc = json.loads(src.with_suffix(".pt.json").read_text())
    if callable(sidecar):
        sidecar(doc)
    if sidecar is not DELETE:
        text = sidecar if isinstance(sidecar, str) else json.dumps(doc)
        pt.with_suffix(".pt.json").write_text(text)
    return str(pt)


def _torch_bytes(value: Any) -> bytes:
    import io

    import torch

    buf = io.BytesIO()
    torch.save(value, buf)
    return buf.getvalue()


for _name, _sidecar, _weights_bytes, _why in [
    ("no-sidecar", DELETE, None, "sidecar"), ("sidecar-truncated", '{"format": "handoverkit-hanet', None, "json"),
    ("sidecar-list", "[]", None, "format"), ("sidecar-format", _meta("format", "x"), None, "format"),
    ("config-missing", _meta("config", DELETE), None, "config"), ("config-text", _meta("config", "cpu"), None, "config"),
    ("backbone-unknown", _meta("config.backbone", "vgg"), None, "backbone"),
    ("thetas-number", _meta("config.thetas_deg", 45), None, "thetas_deg"),
    ("thetas-text", _meta("config.thetas_deg", ["a", "b"]), None, "thetas_deg"),
    ("thetas-nan", _meta("config.thetas_deg", [math.nan] * 4), None, "thetas_deg"),
    ("depth-only-text", _meta("config.depth_only", "no"), None, "depth_only"),
    ("pt-empty", None, b"", "net.pt"), ("pt-text", None, BAD_BYTES["text"], "net.pt"),
    ("pt-truncated", None, "truncate", "net.pt"), ("pt-list", None, "list", "net.pt"),
    ("pt-wrong-tensors", None, "tensors", "net.pt"), ("pt-other-backbone", None, "depth", "net.pt"),
]:
    def _build(tmp: Path, s: Any = _sidecar, w: Any = _weights_bytes) -> list[str]:
        from handoverkit.learning.hanet.predict import SHIPPED_WEIGHTS, WEIGHTS_DIR

        if w == "truncate":
            w = (WEIGHTS_DIR / SHIPPED_WEIGHTS["fed-hanet"]).read_bytes()[:5000]
        elif w == "list":
            w = _torch_bytes([1, 2, 3])
        elif w == "tensors":
            import torch

            w = _torch_bytes({"weight": torch.zeros(3)})
        elif w == "depth":
            w = (WEIGHTS_DIR / SHIPPED_WEIGHTS["fed-hanet-depth"]).read_bytes()
        return _grasp(tmp, model=_weights(tmp, s, w))
    case(f"grasp-weights-{_name}", _why)(_build)
case("grasp-model-unknown", "shipped name")(lambda tmp: _grasp(tmp, model="hanet-9000"))
case("grasp-model-folder", "shipped name")(lambda tmp: _grasp(tmp, model=str(_folder(tmp / "m.pt"))))


def _segment(tmp: Path, *, rgb: Path | None = None, depth: Path | None = None, weights: str | None = None,
             extra: tuple[str, ...] = ()) -> list[str]:
    r, d = _images(tmp)
    return ["affordance", "segment", str(rgb or r), *(["--depth", str(depth)] if depth else []),
            *(["--weights", weights] if weights else []), "--out", str(tmp / OUT / "keep.npy"),
            "--overlay", str(tmp / OUT / "keep.png"), *extra]


for _name, _data in _IMAGE_BYTES + [("16bit", _rgb().astype(np.uint16) * 100)]:
    case(f"affordance-rgb-{_name}", "x.png")(lambda tmp, d=_data: _segment(tmp, rgb=_bad_image(tmp, "x.png", d)))
for _name, _data, _why in [
    ("int", np.zeros((48, 64), np.int32), "float"), ("3d", np.zeros((48, 64, 3), np.float32), "h x w"),
    ("other-size", np.zeros((24, 32), np.float32), "must match"), ("strings", np.full((48, 64), "x"), "float"),
    ("nan", np.full((48, 64), np.nan, np.float32), None), ("object", np.array([None], dtype=object), "npy"),
]:
    if _why is not None:
        case(f"affordance-depth-{_name}", "x.npy", _why)(
            lambda tmp, d=_data: _segment(tmp, depth=_bad_image(tmp, "x.npy", d)))
for _name, _data in _IMAGE_BYTES + [("8bit", np.zeros((48, 64), np.uint8))]:
    case(f"affordance-depth-png-{_name}", "x.png")(lambda tmp, d=_data: _segment(tmp, depth=_bad_image(tmp, "x.png", d)))


def _aff_weights(tmp: Path, meta: Any = None, weights: bytes | None = None) -> str:
    from handoverkit.perception.affordance_segmenter import DEFAULT_WEIGHTS

    pt = tmp / "w" / "aff.pt"
    pt.parent.mkdir()
    pt.write_bytes(DEFAULT_WEIGHTS.read_bytes() if weights is None else weights)
    doc = json.loads(DEFAULT_WEIGHTS.with_suffix(".json").read_text())
    if callable(meta):
        meta(doc)
    if meta is not DELETE:
        pt.with_suffix(".json").write_text(meta if isinstance(meta, str) else json.dumps(doc))
    return str(pt)


for _name, _m, _w, _why in [
    ("missing-json", DELETE, None, "aff.json"), ("json-truncated", '{"net": {', None, "aff.pt"),
    ("json-list", "[1]", None, "aff.pt"), ("net-missing", _meta("net", DELETE), None, "aff.pt"),
    ("net-unknown-key", lambda d: d["net"].update(layers=99), None, "aff.pt"),
    ("classes-wrong", _meta("classes", ["background", "grasp"]), None, "classes"),
    ("pt-empty", None, b"", "aff.pt"), ("pt-text", None, BAD_BYTES["text"], "aff.pt"),
]:
    case(f"affordance-weights-{_name}", _why)(lambda tmp, m=_m, w=_w: _segment(tmp, weights=_aff_weights(tmp, m, w)))
case("affordance-weights-missing", "nope.pt")(lambda tmp: _segment(tmp, weights=str(tmp / "nope.pt")))
case("affordance-out-not-npy", "--out")(lambda tmp: _segment(tmp)[:-4] + ["--out", str(tmp / OUT / "keep.txt")])
case("affordance-overlay-not-png", "--overlay")(lambda tmp: _segment(tmp)[:-2] + ["--overlay", str(tmp / OUT / "keep.txt")])
case("affordance-depth-scale-nan", "--depth-scale")(lambda tmp: _segment(tmp, extra=("--depth-scale", "nan")))
for _name, _value in [("zero", "0"), ("negative", "-525"), ("nan", "nan"), ("inf", "inf")]:
    case(f"affordance-focal-{_name}", "focal_px")(lambda tmp, v=_value: _segment(tmp, extra=("--focal-px", v)))


# ---- results files (`report`) ----------------------------------------------------------------
def _outcome() -> dict:
    return {"episode_id": "pinch-banana_0", "scene": "pinch-banana", "policy": "oracle-parallel-jaw", "seed": 0,
            "status": "success", "reason": "held in the goal region", "max_human_force_n": 3.5, "release_time_s": 2.0,
            "timings": {"perception_s": 0.1, "planning_s": 0.1, "execution_s": 1.0, "total_s": 1.2, "sim_time_s": 5.0},
            "metrics": {"object": "banana"}, "events": [[1.0, "release"]]}


def _report(tmp: Path, lines: list[str], *extra: str) -> list[str]:
    path = _write(tmp / "results.jsonl", "".join(line + "\n" for line in lines))
    return ["report", str(path), "--plot", str(tmp / OUT / "keep.png"), *extra]


def _result(name: str, field: str, value: Any, *expect: str) -> None:
    case(f"results-{name}", "results.jsonl:2", *expect)(
        lambda tmp: _report(tmp, [json.dumps(_outcome()), json.dumps(_set(_outcome(), field, value))]))


for _name, _field, _value, _why in [
    ("status-unknown", "status", "won", "status"), ("status-missing", "status", DELETE, "status"),
    ("seed-text", "seed", "zero", "seed"), ("seed-float", "seed", 1.5, "seed"), ("scene-number", "scene", 3, "scene"),
    ("policy-null", "policy", None, "policy"), ("force-text", "max_human_force_n", "high", "max_human_force_n"),
    ("force-nan", "max_human_force_n", math.nan, "max_human_force_n"),
    ("force-huge", "max_human_force_n", 1e309, "max_human_force_n"), ("force-bool", "max_human_force_n", True, "max_human_force_n"),
    ("timings-list", "timings", [1, 2], "timings"), ("timings-unknown", "timings.gpu_s", 1.0, "gpu_s"),
    ("timings-text", "timings.total_s", "1 s", "total_s"), ("timings-negative", "timings.total_s", -5.0, "total_s"),
    ("timings-nan", "timings.perception_s", math.nan, "perception_s"), ("metrics-list", "metrics", [1], "metrics"),
("events-dict", "events", {"a": 1}, "events"),
    ("release-text", "release_time_s", "soon", "release_time_s"), ("extra-key", "colour", "red", "colour"),
    ("reason-missing", "reason", DELETE, "reason"), ("episode-id-list", "episode_id", ["a"], "episode_id"),
]:
    _result(_name, _field, _value, _why)
for _name, _line in [("not-json", "{status: success}"), ("list", "[1, 2, 3]"), ("number", "42"), ("null", "null"),
                     ("string", '"success"')]:
    case(f"results-line-{_name}", "results.jsonl:2")(
        lambda tmp, s=_line: _report(tmp, [json.dumps(_outcome()), s]))
case("results-empty-file", "results.jsonl", "no episode")(lambda tmp: _report(tmp, []))
case("results-blank-lines", "results.jsonl", "no episode")(lambda tmp: _report(tmp, ["", "  "]))
case("results-only-torn-line", "results.jsonl", "no episode")(
    lambda tmp: ["report", str(_write(tmp / "results.jsonl", json.dumps(_outcome())[:40]))])
case("results-binary", "results.jsonl")(lambda tmp: ["report", str(_write(tmp / "results.jsonl", BAD_BYTES["binary"]))])
case("results-missing", "no results file")(lambda tmp: ["report", str(tmp / "none.jsonl")])
case("results-folder-empty", "without results files")(lambda tmp: ["report", str(_folder(tmp / "r"))])
case("results-folder-jsonl-dir", "x.jsonl")(lambda tmp: ["report", str(_folder(tmp / "r" / "x.jsonl").parent)])
case("results-plot-is-folder", "fig.png", "folder")(
    lambda tmp: _report(tmp, [json.dumps(_outcome())])[:-2] + ["--plot", str(_folder(tmp / OUT / "fig.png"))])
case("results-plot-unknown-format", "figure", "keep.txt", "'txt'")(
    lambda tmp: _report(tmp, [json.dumps(_outcome())])[:-2] + ["--plot", str(tmp / OUT / "keep.txt")])
case("results-by-unknown", "--by")(lambda tmp: _report(tmp, [json.dumps(_outcome())], "--by", "colour"))
case("results-by-empty", "--by")(lambda tmp: _report(tmp, [json.dumps(_outcome())], "--by", ","))


# ---- plugins (`--plugin`, the scenes, objects and pipelines a user registers) ----------------
def _plugin(name: str, source: bytes | None, *expect: str, spec: str = "myplugin.py") -> None:
    def build(tmp: Path) -> list[str]:
        if source is not None:
            _write(tmp / "myplugin.py", source)
        return ["--plugin", str(tmp / spec), "scene", "list"]
    case(f"plugin-{name}", "myplugin", *expect)(build)


_plugin("missing", None, "no")
_plugin("syntax-error", b"def register(:\n", "syntaxerror")
_plugin("raises", b"raise RuntimeError('boom')\n", "boom")
_plugin("binary", BAD_BYTES["binary"], "myplugin")
_plugin("no-function", b"x = 1\n", "nothere", spec="myplugin.py:nothere")
_plugin("function-raises", b"def register():\n    raise ValueError('bad scene')\n", "bad scene", spec="myplugin.py:register")


# ---- HANet data folders (`federated train`) --------------------------------------------------
def _site(tmp: Path, name: str = "site") -> Path:
    from handoverkit.learning.hanet.dataset import write_site

    n, h, w = 2, 24, 32
    labels = np.zeros((n, 4, h, w), np.uint8)
    labels[:, :, 10, 10] = 1
    return write_site(tmp / name, site=name, rgb=np.zeros((n, h, w, 3), np.uint8),
                      depth_m=np.full((n, h, w), 0.5, np.float16), labels=labels, shard_size=2)


def _train(tmp: Path, site: Path) -> list[str]:
    test = _site(tmp, "test")
    return ["federated", "train", "--sites", str(site), "--tests", str(test), "--out", str(tmp / OUT),
            "--epochs", "1", "--backbone", "micro"]


def _fed(name: str, mutate: Callable[[Path], Any], *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        site = _site(tmp)
        mutate(site)
        return _train(tmp, site)
    case(f"hanet-data-{name}", *expect)(build)


def _manifest(field: str, value: Any) -> Callable[[Path], Any]:
    def edit(site: Path) -> None:
        p = site / "manifest.json"
        p.write_text(json.dumps(_set(json.loads(p.read_text()), field, value)))
    return edit


def _shard(**arrays: Any) -> Callable[[Path], Any]:
    def edit(site: Path) -> None:
        p = site / "shard_000.npz"
        with np.load(p) as z:
            d = {k: z[k] for k in z.files}
        d.update(arrays)
        np.savez(p, **{k: v for k, v in d.items() if v is not None})
    return edit


_fed("manifest-truncated", lambda s: _truncate(s / "manifest.json"), "manifest.json", "json")
_fed("manifest-missing", lambda s: (s / "manifest.json").unlink(), "manifest.json")
_fed("manifest-list", lambda s: _write(s / "manifest.json", b"[]"), "manifest.json", "format")
_fed("manifest-count", _manifest("count", 99), "count")
_fed("manifest-count-text", _manifest("count", "two"), "manifest.json", "count")
_fed("manifest-size", _manifest("size_px", [24]), "size_px")
_fed("manifest-thetas-text", _manifest("thetas_deg", ["a"]), "manifest.json", "thetas_deg")
_fed("manifest-thetas-number", _manifest("thetas_deg", 4), "manifest.json", "thetas_deg")
_fed("no-shards", lambda s: (s / "shard_000.npz").unlink(), "no shard")
_fed("shard-truncated", lambda s: _truncate(s / "shard_000.npz"), "shard_000.npz")
_fed("shard-no-labels", _shard(labels=None), "labels")
_fed("shard-rgb-float", _shard(rgb=np.zeros((2, 24, 32, 3), np.float32)), "rgb")
_fed("shard-depth-nan", _shard(depth_m=np.full((2, 24, 32), np.nan, np.float16)), "depth_m")
_fed("shard-labels-7", _shard(labels=np.full((2, 4, 24, 32), 7, np.uint8)), "labels")
case("hanet-data-folder-missing", "does not exist")(lambda tmp: _train(tmp, tmp / "none"))
case("hanet-data-folder-empty", "manifest.json")(lambda tmp: _train(tmp, _folder(tmp / "e")))


def _simulate(tmp: Path, site: Path, *extra: str) -> list[str]:
    return ["federated", "simulate", "--sites", str(site), "--out", str(tmp / OUT), "--rounds", "1", "--epochs", "1",
            "--backbone", "micro", *extra]


def _sim(name: str, mutate: Callable[[Path], Any], *expect: str, as_test: bool = False) -> None:
    def build(tmp: Path) -> list[str]:
        site = _site(tmp)
        if not as_test:
            mutate(site)
            return _simulate(tmp, site)
        test = _site(tmp, "test")
        mutate(test)
        return _simulate(tmp, site, "--tests", str(test))
    case(f"federated-simulate-{'tests' if as_test else 'sites'}-{name}", *expect)(build)


_sim("manifest-truncated", lambda s: _truncate(s / "manifest.json"), "manifest.json", "json")
_sim("manifest-list", lambda s: _write(s / "manifest.json", b"[]"), "manifest.json", "format")
_sim("manifest-size", _manifest("size_px", "24x32"), "size_px")
_sim("manifest-format", _manifest("format", "hanet/0"), "format")
_sim("manifest-missing", lambda s: (s / "manifest.json").unlink(), "manifest.json", as_test=True)
_sim("manifest-no-site", _manifest("site", DELETE), "site", as_test=True)
case("federated-simulate-sites-missing", "does not exist")(lambda tmp: _simulate(tmp, tmp / "none"))


def _compare(tmp: Path, model: str, tests: Path | None = None) -> list[str]:
    return ["experiment", "fed-compare", "--model", model, "--out", str(tmp / OUT), "--tests", str(tests or _site(tmp))]


case("fed-compare-model-no-ref", "name=ref")(lambda tmp: _compare(tmp, "fed-hanet"))
case("fed-compare-model-unknown", "shipped name")(lambda tmp: _compare(tmp, "a=hanet-9000"))
case("fed-compare-weights-text", "net.pt")(lambda tmp: _compare(tmp, "a=" + _weights(tmp, None, BAD_BYTES["text"])))
case("fed-compare-weights-no-sidecar", "sidecar")(lambda tmp: _compare(tmp, "a=" + _weights(tmp, DELETE)))
def _truncated_site(tmp: Path) -> Path:
    site = _site(tmp)
    _truncate(site / "manifest.json")
    return site


case("fed-compare-tests-truncated", "manifest.json")(lambda tmp: _compare(tmp, "a=fed-hanet", _truncated_site(tmp)))
case("fed-compare-tests-empty-folder", "manifest.json")(
    lambda tmp: _compare(tmp, "a=fed-hanet", _folder(tmp / "e")))


def _hanet_out(tmp: Path, manifest: bytes | None, *extra: str) -> list[str]:
    out = tmp / OUT / "site"
    if manifest is not None:
        _write(out / "manifest.json", manifest)
    return ["dataset", "hanet", "--site", "office", "--out", str(out), "--images", "1", "--quiet", *extra]


case("dataset-hanet-site-unknown", "unknown site", "nowhere")(
    lambda tmp: _hanet_out(tmp, None)[:2] + ["--site", "nowhere", "--out", str(tmp / OUT / "s")])
case("dataset-hanet-size-bad", "size", "10x10")(lambda tmp: _hanet_out(tmp, None, "--size-px", "10x10"))
case("dataset-hanet-jobs-zero", "--jobs")(lambda tmp: _hanet_out(tmp, None, "--jobs", "0"))
case("dataset-hanet-out-other-options", "other options")(
    lambda tmp: _hanet_out(tmp, json.dumps({"site": "medbed", "seed": 4}).encode()))
case("dataset-hanet-out-manifest-list", "manifest.json")(lambda tmp: _hanet_out(tmp, b"[1, 2]"))
case("dataset-hanet-out-manifest-number", "manifest.json")(lambda tmp: _hanet_out(tmp, b"3"))


# ---- policy overrides (`episode --set`): checked before any episode runs or any result is written
def _episode_set(value: str, *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        _write(tmp / OUT / "episodes.jsonl", json.dumps(_outcome()) + "\n")  # earlier results: must stay as they are
        return ["episode", "open-palm-golf-ball", "--policy", "soft-open-palm", "--episodes", "1", "--resume",
                "--out", str(tmp / OUT), "--set", value]
    case(f"episode-set-{value}", *expect)(build)


for _value, _why in [("x", "field=value"), ("no_field=1", "unknown field 'no_field'"), ("force_threshold_n=abc", "number"),
                     ("force_threshold_n=nan", "finite"), ("force_threshold_n=1e400", "finite"),
                     ("force_threshold_n=-5", "positive")]:
    _episode_set(_value, "force_threshold_n" if _value.startswith("force") else _why, _why)


# ---- a user's mesh (`object add`) and object file (`--object OBJECT.json`): issue 32, item 2 ----
_CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x in (0, .05) for y in (0, .05) for z in (0, .05)) + "".join(
    f"f {a} {b} {c}\n" for a, b, c in [(1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2), (3, 4, 8),
                                       (3, 8, 7), (1, 3, 7), (1, 7, 5), (2, 6, 8), (2, 8, 4)])


def _add_case(id: str, mesh_name: str, content: str | None, extra: tuple[str, ...], *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        if content is not None:
            _write(tmp / mesh_name, content)
        return ["object", "add", str(tmp / mesh_name), *extra, "--out", str(tmp / OUT / "new.json")]
    case(f"object-add-{id}", mesh_name, *expect)(build)


_add_case("missing-mesh", "gone.obj", None, (), "not found", ".obj, .stl or .ply")
_add_case("unknown-up-axis", "cube.obj", _CUBE_OBJ, ("--up-axis", "up"), "--up-axis 'up'", "accepted: +z")
_add_case("millimetres", "mm.obj", _CUBE_OBJ.replace(".05", "500"), (), "no hand-held object", "--size-m", "--scale")
_add_case("nan-vertex", "nan.obj", _CUBE_OBJ.replace("v 0 0 0", "v nan 0 0"), (), "not finite")
_add_case("empty-mesh", "empty.obj", "# nothing\n", (), "holds no triangles")
_add_case("bad-affordance", "cube.obj", _CUBE_OBJ, ("--affordance", "hold"), "affordance 'hold'", "accepted: grasp")
_add_case("part-no-label", "head.obj", _CUBE_OBJ, ("--part", "head.obj"), "file=affordance")
_add_case("colour-out-of-range", "cube.obj", _CUBE_OBJ, ("--rgba", "1", "2", "0", "1"), "--rgba must be 4 numbers in [0, 1]")


def _scene_object(id: str, doc: Any, *expect: str) -> None:
    def build(tmp: Path) -> list[str]:
        _write(tmp / "cube.obj", _CUBE_OBJ)
        _write(tmp / "mine.json", doc if isinstance(doc, str) else json.dumps(doc))
        return ["scene", "render", "pinch-banana", "--object", str(tmp / "mine.json"), "--out", str(tmp / OUT)]
    case(f"object-file-{id}", "mine.json", *expect)(build)


_OBJ_DOC = {"format": "handoverkit-object/1", "mesh": "cube.obj"}
case("object-file-missing", "nope.json", "not found", "object add")(
    lambda tmp: ["scene", "render", "pinch-banana", "--object", str(tmp / "nope.json"), "--out", str(tmp / OUT)])
_scene_object("not-json", "{mesh", "not json")
_scene_object("format", {**_OBJ_DOC, "format": "obj/9"}, "format", "handoverkit-object/1")
_scene_object("unknown-key", {**_OBJ_DOC, "colour": "red"}, "unknown keys", "colour")
_scene_object("size-text", {**_OBJ_DOC, "size_m": "10 cm"}, "size_m", "a length")
_scene_object("no-mesh", {"format": "handoverkit-object/1"}, "'mesh'", "'parts'")
_scene_object("named-as-builtin", {**_OBJ_DOC, "name": "hammer"}, "'hammer'", "registered already")
_scene_object("colour-out-of-range", {**_OBJ_DOC, "rgba": [1, 2, 0, 1]}, "cube.obj", "rgba must be 4 numbers in [0, 1]")
