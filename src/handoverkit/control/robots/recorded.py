"""Record any Robot's episode to a folder, and replay it: a pipeline's perception and decisions re-run
offline, deterministically, from what the robot sensed.

    recorder = RobotRecorder(robot, "runs/rec")   # wraps a SimRobot or a real arm
    ... drive `recorder` instead of `robot` ...
    recorder.close()                              # writes robot.json, periods.npz, frames/
    replay = RecordedRobot("runs/rec")            # the same Robot interface, fed from the folder

What is recorded: the robot's description (effector, cameras, home and limits, control period),
its state at every control period (time, joints, tool pose, raw wrist force and torque, contact
force, hand state), every camera frame read with its time stamp (compressed .npz: colour, depth,
intrinsics, camera pose), and every inverse-kinematics answer in call order. The replay returns
the state of the period it is in, the frames in the order they were read and the IK answers in
order; it checks that each IK question is the one asked when recording, so a pipeline that
decides differently is told so (ReplayDivergedError) instead of silently fed wrong answers.
Commands to a replayed robot do nothing: the recording already holds their effect.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import HandoverTask, IKSolution, Indicator, Robot, Wrench
from handoverkit.control.robots.passthrough import PassThroughRobot
from handoverkit.control.robots.playback import PlaybackCommands
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import EffectorInfo, EffectorKind, EffectorState
from handoverkit.core.errors import HandoverkitError, PlanningError, SensorError, UnknownNameError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.base import CameraSource

FORMAT = "handoverkit-robot-recording/1"


class ReplayDivergedError(HandoverkitError):
    """The replayed pipeline asked for something the recorded one did not."""


def _state_row(robot: Robot) -> dict[str, NDArray[np.float64]]:
    pose = robot.tool_pose()
    st = robot.effector_state()
    return {"t": np.array(robot.time_s), "q": robot.joint_positions_rad(),
            "tool": np.concatenate([pose.position_m, pose.quat_wxyz]), "force_raw": robot.raw_wrist_force_n(),
            "torque": robot.wrist_wrench().torque_nm, "contact": np.array(robot.contact_force_n()),
            "eff": np.array([st.command, st.closure, np.nan if st.jaw_width_m is None else st.jaw_width_m]),
            "joint_closures": np.array(st.joint_closures, float), "hand_q": np.array(st.joint_positions_rad, float)}


class _RecordingCamera:
    def __init__(self, inner: CameraSource, folder: Path, log: list[dict[str, Any]]) -> None:
        self.inner, self.name, self.folder, self.log = inner, inner.name, folder, log

    def read(self) -> RGBDFrame:
        frame = self.inner.read()
        k = len(self.log)
        path = self.folder / f"{k:05d}_{self.name}.npz"
        i = frame.intrinsics
        np.savez_compressed(path, rgb=frame.rgb, depth_m=frame.depth_m, timestamp_s=frame.timestamp_s,
                            intrinsics=np.array([i.width_px, i.height_px, i.fx_px, i.fy_px, i.cx_px, i.cy_px]),
                            T_world_camera=np.concatenate([frame.T_world_camera.position_m, frame.T_world_camera.quat_wxyz]))
        self.log.append({"camera": self.name, "file": path.name})
        return frame

    def close(self) -> None:
        self.inner.close()


class RobotRecorder(PassThroughRobot):
    """Wraps a Robot, passing every call through and recording what it sensed."""

    def __init__(self, inner: Robot, folder: str | Path) -> None:
        super().__init__(inner)
        self.folder = Path(folder)
        (self.folder / "frames").mkdir(parents=True, exist_ok=True)
        self._frames: list[dict[str, Any]] = []
        self._ik: list[dict[str, Any]] = []
        self._paths: list[dict[str, Any]] = []  # every planned joint path, in call order
        self._rows = [_state_row(inner)]
        self._cameras: dict[str, _RecordingCamera] = {}
        self.trace: list[Any] = []  # what the pipeline decided, set by the caller before close()
        self.extra: dict[str, Any] = {}  # what the caller wants kept with the recording (policy, task)
        self._closed = False

    def tick(self) -> None:
        self.inner.tick()
        self._rows.append(_state_row(self.inner))

    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> NDArray[np.float64]:
        try:
            path = self.inner.plan_joint_path(q_goal_rad, time_budget_s=time_budget_s, algorithm=algorithm)
        except HandoverkitError as exc:
            self._paths.append({"goal": np.asarray(q_goal_rad).tolist(), "error": str(exc)})
            raise
        self._paths.append({"goal": np.asarray(q_goal_rad).tolist(), "path": np.asarray(path).tolist()})
        return path

    def laser_scan(self) -> LaserScan:
        scan = self.inner.laser_scan()
        k = len(self._frames)
        path = self.folder / "frames" / f"{k:05d}_{scan.scanner_name}.npz"
        T = scan.T_world_scanner
        np.savez_compressed(path, angles_rad=scan.angles_rad, ranges_m=scan.ranges_m, timestamp_s=scan.timestamp_s,
                            range_limits_m=np.array([scan.range_min_m, scan.range_max_m]),
                            T_world_scanner=np.concatenate([T.position_m, T.quat_wxyz]))
        self._frames.append({"laser": scan.scanner_name, "file": path.name})
        return scan

    def camera(self, name: str) -> CameraSource:
        if name not in self._cameras:
            self._cameras[name] = _RecordingCamera(self.inner.camera(name), self.folder / "frames", self._frames)
        return self._cameras[name]

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3) -> IKSolution:
        res = self.inner.solve_ik(pose, q_seed_rad, max_iters=max_iters, tol_pos_m=tol_pos_m)
        self._ik.append({"pose": [*pose.position_m, *pose.quat_wxyz], "seed": np.asarray(q_seed_rad).tolist(),
                         "q": res.q_rad.tolist(), "pos_err": res.position_error_m, "rot_err": res.rotation_error_rad,
                         "converged": bool(res.converged)})
        return res

    def close(self) -> None:
        """Write the recording (also after a crash: the episode runner closes in `finally`)."""
        if self._closed:
            return
        self._closed = True
        lo, hi = self.inner.joint_limits_rad
        e = self.effector
        meta = {"format": FORMAT, "name": self.name, "control_period_s": self.control_period_s,
                "effector": {"name": e.name, "kind": e.kind.value, "max_aperture_m": e.max_aperture_m,
                             "closing_reach_m": e.closing_reach_m, "preshape_closure": e.preshape_closure},
                "cameras": list(self.inner.camera_names()), "home_joints_rad": self.inner.home_joints_rad.tolist(),
                "joint_limits_rad": [lo.tolist(), hi.tolist()], "frames": self._frames, "ik": self._ik,
                "paths": self._paths, "has_laser": self.inner.has_laser(),
                "base_pose": [*self.inner.base_pose().position_m, *self.inner.base_pose().quat_wxyz],
                "trace": self.trace, **self.extra}
        np.savez_compressed(self.folder / "periods.npz",
                            **{k: np.stack([r[k] for r in self._rows]) for k in self._rows[0]})
        (self.folder / "robot.json").write_text(json.dumps(meta))
        self.inner.close()


# ---- reading a recording: every field checked when the folder is opened, so that a damaged --------
# recording is refused with the file and the field at once, not with a traceback mid-replay.
def _finite(value: Any, n: int | None = None) -> bool:
    """A finite number (n None) or a list of n finite numbers (n -1: any length)."""
    def num(v: Any) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)
    if n is None:
        return num(value)
    return isinstance(value, list) and (n < 0 or len(value) == n) and all(num(v) for v in value)


def _read_meta(path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise SensorError(f"{path}: cannot be read as JSON ({' '.join(str(exc).split())})") from None
    def bad(field: str, accepted: str) -> SensorError:
        got = repr(meta[field])[:80] if field in meta else "nothing (missing)"
        return SensorError(f"{path}: {field}: expected {accepted}, got {got}")
    if not isinstance(meta, dict):
        raise SensorError(f"{path}: expected a JSON object (a {FORMAT} description), got {type(meta).__name__}")
    if meta.get("format") != FORMAT:
        raise SensorError(f"{path}: format {meta.get('format')!r}; this version reads {FORMAT!r}")
    if not isinstance(meta.get("name"), str):
        raise bad("name", "the robot's name (a string)")
    if not (_finite(meta.get("control_period_s")) and meta["control_period_s"] > 0):
        raise bad("control_period_s", "a positive number of seconds")
    e = meta.get("effector")
    kinds = ", ".join(k.value for k in EffectorKind)
    if not (isinstance(e, dict) and isinstance(e.get("name"), str) and e.get("kind") in {k.value for k in EffectorKind}
            and _finite(e.get("max_aperture_m")) and _finite(e.get("closing_reach_m", 0.0))
            and (e.get("preshape_closure") is None or _finite(e["preshape_closure"]))):
        raise bad("effector", f"an object with name, kind ({kinds}), max_aperture_m, closing_reach_m and optionally "
                  "preshape_closure (a number)")
    if not (isinstance(meta.get("cameras"), list) and all(isinstance(c, str) for c in meta["cameras"])):
        raise bad("cameras", "a list of camera names")
    if not (_finite(meta.get("home_joints_rad"), -1) and meta["home_joints_rad"]):
        raise bad("home_joints_rad", "a list of joint angles (rad)")
    n = len(meta["home_joints_rad"])
    lim = meta.get("joint_limits_rad")
    if not (isinstance(lim, list) and len(lim) == 2 and all(_finite(v, n) for v in lim)):
        raise bad("joint_limits_rad", f"[lower, upper], two lists of {n} finite angles (rad), one per home_joints_rad")
    if "base_pose" in meta and not (_finite(meta["base_pose"], 7) and np.linalg.norm(meta["base_pose"][3:]) > 1e-9):
        raise bad("base_pose", "7 finite numbers: position (m) and a non-zero quaternion (w, x, y, z)")
    if not isinstance(meta.get("has_laser", False), bool):
        raise bad("has_laser", "true or false")
    for key, fields in (("frames", ("file",)), ("ik", ("pose", "seed", "q", "pos_err", "rot_err", "converged")),
                        ("paths", ("goal",)), ("trace", ())):
        entries = meta.get(key, [])
        if not isinstance(entries, list):
            raise bad(key, "a list")
        for i, entry in enumerate(entries):
            if fields and not (isinstance(entry, dict) and all(f in entry for f in fields)):
                raise SensorError(f"{path}: {key}[{i}]: expected an object with {', '.join(fields)}")
            if key == "paths" and "path" not in entry and "error" not in entry:
                raise SensorError(f"{path}: paths[{i}]: expected a path or an error")
            if not _entry_ok(key, entry):
                raise SensorError(f"{path}: {key}[{i}]: expected numbers in {', '.join(fields)}"
                                  + (" (pose: 7, converged: true or false)" if key == "ik" else ""))
    _check_episode(meta, path)
    return meta


def _entry_ok(key: str, entry: Any) -> bool:
    """The numbers of one recorded IK answer or joint path (a replay hands them to the pipeline)."""
    if key == "ik":
        errors_ok = all(isinstance(entry[k], int | float) and not isinstance(entry[k], bool)  # inf for a failed solve
                        for k in ("pos_err", "rot_err"))
        return (_finite(entry["pose"], 7) and _finite(entry["seed"], -1) and _finite(entry["q"], -1) and errors_ok
                and isinstance(entry["converged"], bool))
    if key == "paths":
        return _finite(entry["goal"], -1) and (
            "path" not in entry or (isinstance(entry["path"], list) and all(_finite(q, -1) for q in entry["path"])))
    return True


def _check_episode(meta: dict[str, Any], path: Path) -> None:
    """What `handoverkit episode --record` adds for a replay: the policy, its overrides, the task."""
    if "policy" in meta and not isinstance(meta["policy"], str):
        raise SensorError(f"{path}: policy: expected a registered policy's name, got {meta['policy']!r}"[:300])
    overrides = meta.get("overrides", [])
    if not (isinstance(overrides, list) and all(isinstance(o, str) and "=" in o for o in overrides)):
        raise SensorError(f"{path}: overrides: expected a list of 'field=value' strings, got {overrides!r}"[:300])
    if "task" not in meta:
        return
    task, names = meta["task"], [f.name for f in dataclasses.fields(HandoverTask)]
    if not isinstance(task, dict) or set(task) != set(names):
        got = sorted(task) if isinstance(task, dict) else repr(task)
        raise SensorError(f"{path}: task: expected an object with {', '.join(names)}, got {got}"[:300])
    for name, value in task.items():
        n = 3 if name == "goal_position_m" else None
        if not _finite(value, n):
            raise SensorError(f"{path}: task.{name}: expected {f'{n} finite numbers' if n else 'a finite number'}, "
                              f"got {value!r}"[:300])


_PERIOD_COLUMNS = {"t": 0, "q": -1, "tool": 7, "force_raw": 3, "torque": 3, "contact": 0, "eff": 3,
                   "joint_closures": None, "hand_q": None}  # 0: one value a period; None: any count a period


def _read_periods(path: Path, joints: int) -> dict[str, NDArray[Any]]:
    try:  # the file opened here, so that it is closed also when numpy cannot read it
        with path.open("rb") as fh:
            z = np.load(fh, allow_pickle=False)
            if not hasattr(z, "files"):
                raise ValueError("one array, not an .npz archive of the state columns")
            p = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as exc:
        raise SensorError(f"{path}: cannot be read as an .npz archive ({' '.join(str(exc).split())})") from None
    except Exception as exc:  # zipfile raises its own errors for a damaged archive
        raise SensorError(f"{path}: cannot be read as an .npz archive ({type(exc).__name__}: {exc})") from None
    missing = [k for k in _PERIOD_COLUMNS if k not in p]
    if missing:
        raise SensorError(f"{path}: lacks {', '.join(map(repr, missing))}; a recording has {', '.join(_PERIOD_COLUMNS)}")
    n = len(p["t"]) if p["t"].ndim == 1 else 0
    if n == 0:
        raise SensorError(f"{path}: 't' must be a non-empty list of times (s), got shape {p['t'].shape}")
    for key, cols in _PERIOD_COLUMNS.items():
        a = p[key]
        want = (n,) if cols == 0 else (n, joints if cols == -1 else cols)
        if (a.shape != want if cols is not None else (a.ndim != 2 or a.shape[0] != n)) or a.dtype.kind not in "fiu":
            shape = " x ".join(map(str, want)) if cols is not None else f"{n} x K"
            raise SensorError(f"{path}: {key!r} is {' x '.join(map(str, a.shape))} {a.dtype}; expected {shape} numbers")
        finite = np.isfinite(a[:, :2]) if key == "eff" else np.isfinite(a)  # eff[:, 2], the jaw width, is NaN for no jaw
        if not finite.all():
            raise SensorError(f"{path}: {key!r} holds NaN or infinite values")
    return p


def _check_frames(meta: dict[str, Any], path: Path) -> None:
    for i, f in enumerate(meta.get("frames", [])):
        source = f.get("camera", f.get("laser"))
        if not isinstance(source, str) or not isinstance(f["file"], str):
            raise SensorError(f"{path}: frames[{i}]: expected a camera (or laser) name and a file name")
        if "camera" in f and source not in meta["cameras"]:
            raise SensorError(f"{path}: frames[{i}]: camera {source!r} is not one of cameras {meta['cameras']}")
        if not (path.parent / "frames" / f["file"]).is_file():
            raise SensorError(f"{path}: frames[{i}]: frames/{f['file']} is missing")


def _load_frame(path: Path, keys: tuple[str, ...]) -> dict[str, NDArray[Any]]:
    try:
        with path.open("rb") as fh:
            z = np.load(fh, allow_pickle=False)
            missing = [k for k in keys if k not in getattr(z, "files", ())]
            if missing:
                raise SensorError(f"{path}: lacks {', '.join(missing)}")
            return {k: z[k] for k in keys}
    except SensorError:
        raise
    except Exception as exc:  # a damaged archive: OSError, ValueError, zipfile's own errors
        raise SensorError(f"{path}: not a readable recorded frame ({type(exc).__name__}: {exc})") from None


class _ReplayCamera:
    def __init__(self, robot: RecordedRobot, name: str) -> None:
        self.robot, self.name = robot, name

    def read(self) -> RGBDFrame:
        return self.robot._next_frame(self.name)

    def close(self) -> None:
        pass


class RecordedRobot(PlaybackCommands, Robot):
    """Plays a RobotRecorder folder back through the Robot interface."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        meta_path = self.folder / "robot.json"
        if not meta_path.is_file() or not (self.folder / "periods.npz").is_file():
            raise SensorError(f"{self.folder} is not a robot recording: it needs robot.json and periods.npz "
                              "(written by `handoverkit episode --record DIR`)")
        self.meta = _read_meta(meta_path)
        self._p = _read_periods(self.folder / "periods.npz", len(self.meta["home_joints_rad"]))
        _check_frames(self.meta, meta_path)
        e = self.meta["effector"]
        self.name = f"replay-{self.meta['name']}"
        self.effector = EffectorInfo(name=e["name"], kind=EffectorKind(e["kind"]), max_aperture_m=e["max_aperture_m"],
                                     closing_reach_m=e["closing_reach_m"], preshape_closure=e.get("preshape_closure"))
        self._k = 0
        self._frame_k = 0
        self._ik_k = 0
        self._path_k = 0
        self._tare = np.zeros(3)
        self.indicator = Indicator.READY

    @property
    def periods(self) -> int:
        return len(self._p["t"])

    @property
    def finished(self) -> bool:
        return self._k >= self.periods - 1

    # ---- clock and state of the current period ----------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self._p["t"][self._k])

    @property
    def control_period_s(self) -> float:
        return float(self.meta["control_period_s"])

    def tick(self) -> None:
        if self.finished:
            raise ReplayDivergedError(f"the recording ends at {self.time_s:.3f} s; the replayed run went on")
        self._k += 1

    def camera_names(self) -> tuple[str, ...]:
        return tuple(self.meta["cameras"])

    def base_pose(self) -> Pose:
        b = self.meta.get("base_pose")
        return super().base_pose() if b is None else Pose(position_m=tuple(b[:3]), quat_wxyz=tuple(b[3:]))

    def has_laser(self) -> bool:
        return bool(self.meta.get("has_laser", False))

    def laser_scan(self) -> LaserScan:
        frames = self.meta["frames"]
        if self._frame_k >= len(frames) or "laser" not in frames[self._frame_k]:
            raise ReplayDivergedError(f"frame {self._frame_k}: no laser scan was taken here when recording")
        path = self.folder / "frames" / frames[self._frame_k]["file"]
        z = _load_frame(path, ("T_world_scanner", "range_limits_m", "angles_rad", "ranges_m", "timestamp_s"))
        try:
            T = z["T_world_scanner"]
            lo, hi = z["range_limits_m"]
            scan = LaserScan(angles_rad=z["angles_rad"], ranges_m=z["ranges_m"], timestamp_s=float(z["timestamp_s"]),
                             T_world_scanner=Pose(position_m=tuple(T[:3]), quat_wxyz=tuple(T[3:])),
                             range_min_m=float(lo), range_max_m=float(hi), scanner_name=frames[self._frame_k]["laser"])
        except (TypeError, ValueError) as exc:
            raise SensorError(f"{path}: not a laser scan ({' '.join(str(exc).split())})") from None
        self._frame_k += 1
        return scan

    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> NDArray[np.float64]:
        paths = self.meta.get("paths", [])
        if self._path_k >= len(paths) or not np.allclose(q_goal_rad, paths[self._path_k]["goal"], atol=1e-9):
            raise ReplayDivergedError(f"joint path {self._path_k} was not asked for when recording (or for another goal)")
        rec = paths[self._path_k]
        self._path_k += 1
        if "error" in rec:
            raise PlanningError(rec["error"])
        return np.array(rec["path"])

    def camera(self, name: str) -> CameraSource:
        if name not in self.meta["cameras"]:
            raise UnknownNameError("camera", name, self.meta["cameras"])
        return _ReplayCamera(self, name)

    def _next_frame(self, name: str) -> RGBDFrame:
        frames = self.meta["frames"]
        if self._frame_k >= len(frames) or frames[self._frame_k].get("camera") != name:
            raise ReplayDivergedError(f"frame {self._frame_k} from camera {name!r} was not read when recording")
        path = self.folder / "frames" / frames[self._frame_k]["file"]
        z = _load_frame(path, ("intrinsics", "T_world_camera", "rgb", "depth_m", "timestamp_s"))
        try:
            w, h, fx, fy, cx, cy = z["intrinsics"]
            T = z["T_world_camera"]
            frame = RGBDFrame(rgb=z["rgb"], depth_m=z["depth_m"],
                              intrinsics=CameraIntrinsics(width_px=int(w), height_px=int(h), fx_px=float(fx), fy_px=float(fy),
                                                          cx_px=float(cx), cy_px=float(cy)),
                              T_world_camera=Pose(position_m=tuple(T[:3]), quat_wxyz=tuple(T[3:])),
                              timestamp_s=float(z["timestamp_s"]), camera_name=name)
        except (TypeError, ValueError) as exc:  # SensorError (from the intrinsics or the frame) passes as it is
            raise SensorError(f"{path}: not a camera frame ({' '.join(str(exc).split())})") from None
        self._frame_k += 1
        return frame

    def joint_positions_rad(self) -> NDArray[np.float64]:
        return cast(NDArray[np.float64], self._p["q"][self._k].copy())

    def tool_pose(self) -> Pose:
        v = self._p["tool"][self._k]
        return Pose(position_m=tuple(v[:3]), quat_wxyz=tuple(v[3:]))

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        return cast(NDArray[np.float64], self._p["force_raw"][self._k].copy())

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self._tare = np.asarray(force_n, float).copy()

    def wrist_wrench(self) -> Wrench:
        return Wrench(force_n=self.raw_wrist_force_n() - self._tare, torque_nm=self._p["torque"][self._k].copy())

    def contact_force_n(self) -> float:
        return float(self._p["contact"][self._k])

    def effector_state(self) -> EffectorState:
        command, closure, width = self._p["eff"][self._k]
        return EffectorState(command=float(command), closure=float(closure),
                             jaw_width_m=None if np.isnan(width) else float(width),
                             joint_positions_rad=tuple(float(v) for v in self._p["hand_q"][self._k]),
                             joint_closures=tuple(float(v) for v in self._p["joint_closures"][self._k]))

    @property
    def home_joints_rad(self) -> NDArray[np.float64]:
        return np.array(self.meta["home_joints_rad"])

    @property
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lo, hi = self.meta["joint_limits_rad"]
        return np.array(lo), np.array(hi)

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3) -> IKSolution:
        calls = self.meta["ik"]
        if self._ik_k >= len(calls):
            raise ReplayDivergedError(f"IK question {self._ik_k} was not asked when recording")
        rec = calls[self._ik_k]
        asked = np.concatenate([pose.position_m, pose.quat_wxyz])
        if not (np.allclose(asked, rec["pose"], atol=1e-9) and np.allclose(q_seed_rad, rec["seed"], atol=1e-9)):
            raise ReplayDivergedError(f"IK question {self._ik_k} differs from the recorded one (the pipeline decided "
                                      "differently on replay)")
        self._ik_k += 1
        return IKSolution(q_rad=np.array(rec["q"]), position_error_m=rec["pos_err"],
                          rotation_error_rad=rec["rot_err"], converged=rec["converged"])


__all__ = ["RecordedRobot", "ReplayDivergedError", "RobotRecorder"]
