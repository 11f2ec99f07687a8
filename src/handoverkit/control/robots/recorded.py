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

import json
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution, ImpedanceGains, Indicator, Robot, Wrench
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import EffectorCommand, EffectorInfo, EffectorKind, EffectorState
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


class RobotRecorder(Robot):
    """Wraps a Robot, passing every call through and recording what it sensed."""

    def __init__(self, inner: Robot, folder: str | Path) -> None:
        self.inner, self.folder = inner, Path(folder)
        (self.folder / "frames").mkdir(parents=True, exist_ok=True)
        self.name, self.effector = inner.name, inner.effector
        self._frames: list[dict[str, Any]] = []
        self._ik: list[dict[str, Any]] = []
        self._paths: list[dict[str, Any]] = []  # every planned joint path, in call order
        self._rows = [_state_row(inner)]
        self._cameras: dict[str, _RecordingCamera] = {}
        self.trace: list[Any] = []  # what the pipeline decided, set by the caller before close()
        self.extra: dict[str, Any] = {}  # what the caller wants kept with the recording (policy, task)
        self._closed = False

    time_s = property(lambda self: self.inner.time_s)
    control_period_s = property(lambda self: self.inner.control_period_s)
    home_joints_rad = property(lambda self: self.inner.home_joints_rad)
    joint_limits_rad = property(lambda self: self.inner.joint_limits_rad)

    def tick(self) -> None:
        self.inner.tick()
        self._rows.append(_state_row(self.inner))

    def camera_names(self) -> tuple[str, ...]:
        return self.inner.camera_names()

    def base_pose(self) -> Pose:
        return self.inner.base_pose()

    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0) -> NDArray[np.float64]:
        try:
            path = self.inner.plan_joint_path(q_goal_rad, time_budget_s=time_budget_s)
        except HandoverkitError as exc:
            self._paths.append({"goal": np.asarray(q_goal_rad).tolist(), "error": str(exc)})
            raise
        self._paths.append({"goal": np.asarray(q_goal_rad).tolist(), "path": np.asarray(path).tolist()})
        return path

    def has_laser(self) -> bool:
        return self.inner.has_laser()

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

    def joint_positions_rad(self) -> NDArray[np.float64]:
        return self.inner.joint_positions_rad()

    def tool_pose(self) -> Pose:
        return self.inner.tool_pose()

    def wrist_wrench(self) -> Wrench:
        return self.inner.wrist_wrench()

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        return self.inner.raw_wrist_force_n()

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self.inner.set_wrist_tare(force_n)

    def contact_force_n(self) -> float:
        return self.inner.contact_force_n()

    def effector_state(self) -> EffectorState:
        return self.inner.effector_state()

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3) -> IKSolution:
        res = self.inner.solve_ik(pose, q_seed_rad, max_iters=max_iters, tol_pos_m=tol_pos_m)
        self._ik.append({"pose": [*pose.position_m, *pose.quat_wxyz], "seed": np.asarray(q_seed_rad).tolist(),
                         "q": res.q_rad.tolist(), "pos_err": res.position_error_m, "rot_err": res.rotation_error_rad,
                         "converged": bool(res.converged)})
        return res

    def command_effector(self, command: EffectorCommand) -> None:
        self.inner.command_effector(command)

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        self.inner.servo_joints(q_rad)

    def track_tool(self, pose: Pose) -> bool:
        return self.inner.track_tool(pose)

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        self.inner.set_impedance(target, gains, posture_rad)

    def yield_to_contact(self) -> None:
        self.inner.yield_to_contact()

    def stop(self) -> None:
        self.inner.stop()

    def show(self, indicator: Indicator) -> None:
        self.inner.show(indicator)

    def close(self) -> None:
        """Write the recording (also after a crash: the episode runner closes in `finally`)."""
        if self._closed:
            return
        self._closed = True
        lo, hi = self.inner.joint_limits_rad
        e = self.effector
        meta = {"format": FORMAT, "name": self.name, "control_period_s": self.control_period_s,
                "effector": {"name": e.name, "kind": e.kind.value, "max_aperture_m": e.max_aperture_m,
                             "closing_reach_m": e.closing_reach_m},
                "cameras": list(self.inner.camera_names()), "home_joints_rad": self.inner.home_joints_rad.tolist(),
                "joint_limits_rad": [lo.tolist(), hi.tolist()], "frames": self._frames, "ik": self._ik,
                "paths": self._paths, "has_laser": self.inner.has_laser(),
                "base_pose": [*self.inner.base_pose().position_m, *self.inner.base_pose().quat_wxyz],
                "trace": self.trace, **self.extra}
        np.savez_compressed(self.folder / "periods.npz",
                            **{k: np.stack([r[k] for r in self._rows]) for k in self._rows[0]})
        (self.folder / "robot.json").write_text(json.dumps(meta))
        self.inner.close()


class _ReplayCamera:
    def __init__(self, robot: RecordedRobot, name: str) -> None:
        self.robot, self.name = robot, name

    def read(self) -> RGBDFrame:
        return self.robot._next_frame(self.name)

    def close(self) -> None:
        pass


class RecordedRobot(Robot):
    """Plays a RobotRecorder folder back through the Robot interface."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        meta_path = self.folder / "robot.json"
        if not meta_path.is_file() or not (self.folder / "periods.npz").is_file():
            raise SensorError(f"{self.folder} is not a robot recording: it needs robot.json and periods.npz "
                              "(written by `handoverkit episode --record DIR`)")
        try:
            self.meta = json.loads(meta_path.read_text())
            periods = np.load(self.folder / "periods.npz")
            self._p = {k: periods[k] for k in periods.files}
        except (OSError, ValueError) as exc:
            raise SensorError(f"{self.folder}: the recording cannot be read ({exc})") from None
        if self.meta.get("format") != FORMAT:
            raise SensorError(f"{meta_path}: format {self.meta.get('format')!r}; this version reads {FORMAT!r}")
        e = self.meta["effector"]
        self.name = f"replay-{self.meta['name']}"
        self.effector = EffectorInfo(name=e["name"], kind=EffectorKind(e["kind"]), max_aperture_m=e["max_aperture_m"],
                                     closing_reach_m=e["closing_reach_m"])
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
        with np.load(self.folder / "frames" / frames[self._frame_k]["file"]) as z:
            T = z["T_world_scanner"]
            lo, hi = z["range_limits_m"]
            scan = LaserScan(angles_rad=z["angles_rad"], ranges_m=z["ranges_m"], timestamp_s=float(z["timestamp_s"]),
                             T_world_scanner=Pose(position_m=tuple(T[:3]), quat_wxyz=tuple(T[3:])),
                             range_min_m=float(lo), range_max_m=float(hi), scanner_name=frames[self._frame_k]["laser"])
        self._frame_k += 1
        return scan

    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0) -> NDArray[np.float64]:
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
        with np.load(self.folder / "frames" / frames[self._frame_k]["file"]) as z:
            w, h, fx, fy, cx, cy = z["intrinsics"]
            T = z["T_world_camera"]
            frame = RGBDFrame(rgb=z["rgb"], depth_m=z["depth_m"],
                              intrinsics=CameraIntrinsics(width_px=int(w), height_px=int(h), fx_px=float(fx), fy_px=float(fy),
                                                          cx_px=float(cx), cy_px=float(cy)),
                              T_world_camera=Pose(position_m=tuple(T[:3]), quat_wxyz=tuple(T[3:])),
                              timestamp_s=float(z["timestamp_s"]), camera_name=name)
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

    # ---- commands: the recording already holds their effect ------------------------------------
    def command_effector(self, command: EffectorCommand) -> None:
        pass

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        pass

    def track_tool(self, pose: Pose) -> bool:
        return True

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        pass

    def yield_to_contact(self) -> None:
        pass

    def stop(self) -> None:
        pass

    def show(self, indicator: Indicator) -> None:
        self.indicator = indicator


__all__ = ["RecordedRobot", "ReplayDivergedError", "RobotRecorder"]
