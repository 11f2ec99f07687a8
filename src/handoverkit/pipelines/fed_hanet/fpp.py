"""`fed-hanet-fpp`: the wrist camera tours the seed's five approach directions (the psi-90 view
first, which also locates the offer), then a closed-loop approach at `closed_loop_hz`."""
from __future__ import annotations

from dataclasses import replace
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import Motion, PerceptionSnapshot
from handoverkit.control.motion import MIN_JERK_PEAK_RATIO
from handoverkit.control.robots.base import HandoverTask, Indicator, Robot
from handoverkit.core.errors import PerceptionError
from handoverkit.core.geometry import Pose
from handoverkit.pipelines.fed_hanet.config import FedHANetFPPConfig
from handoverkit.pipelines.fed_hanet.grasp import GraspChoice, backed_off, closer_camera, followed_target
from handoverkit.pipelines.fed_hanet.perception import frame_points
from handoverkit.pipelines.fed_hanet.strategy import DEPTH_SEARCH_PX, FedHANetBase
from handoverkit.pipelines.fed_hanet.views import depth_at, foreground_center, view_pose


class FedHANetFPP(FedHANetBase):
    """First-person perspective: the wrist camera visits the five directions, then a closed-loop approach."""

    name = "fed-hanet-fpp"
    config_class = FedHANetFPPConfig

    def start(self, robot: Robot, task: HandoverTask) -> None:
        super().start(robot, task)
        if "wrist" not in robot.camera_names():
            raise PerceptionError(f"fed-hanet-fpp needs the wrist camera 'wrist'; the robot has {', '.join(robot.camera_names())}")
        frame = robot.camera("wrist").read()
        # The camera's mounting on the tool, from the robot's own pose and the camera's calibration.
        self.T_tool_camera = robot.tool_pose().inverse().compose(frame.T_world_camera)
        self.infer_s = []
        self.object_m = self.base + np.asarray(self.config.search_point_m)
        # (psi, camera pose), facing the user first: that view also finds where the offer is
        self.queue: list[tuple[float, Pose]] = [(p, self._camera_at(p)) for p in sorted(self.config.psi_deg, reverse=True)]
        self.located = False
        self.best: GraspChoice | None = None
        self.retries = 0
        self.touring = False  # a tour to queue[0]'s view is under way (the spine follows it: Motion.tour)
        self.visited: list[dict[str, Any]] = []
        self.q_last = robot.joint_positions_rad()

    def _camera_at(self, psi: float) -> Pose:
        cfg = self.config
        return view_pose(self.object_m, psi, self.toward_user(self.object_m), distance_m=cfg.view_distance_m,
                         elevation_deg=cfg.view_elevation_deg)

    def _joints_for(self, robot: Robot, cam: Pose) -> NDArray[np.float64] | None:
        """Joints that put the wrist camera at `cam`, rolled about its line of sight (quarter
        turns) as the arm gets there with the least joint motion; None when no roll is reachable."""
        best: NDArray[np.float64] | None = None
        for roll_deg in (0.0, 90.0, -90.0, 180.0):
            c, s_ = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
            R = cam.rotation @ np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
            rolled = Pose.from_matrix(np.block([[R, np.asarray(cam.position_m)[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
            res = robot.solve_ik(rolled.compose(self.T_tool_camera.inverse()), self.q_last)
            if res.converged and (best is None or np.abs(res.q_rad - self.q_last).max() < np.abs(best - self.q_last).max()):
                best = res.q_rad
        return best

    def observe(self, robot: Robot, motion: Motion) -> bool:
        """The wrist camera's tour of the views: the arm is sent to the next view (the spine follows
        the tour, pausing it while a person is pressed), and looks once it has settled there."""
        cfg = self.config
        if self.touring:  # arrived: look from here
            self.touring = False
            robot.show(Indicator.READY)
            self._look(robot, self.queue[0][0])
            return False
        q_goal: NDArray[np.float64] | None = None
        while self.queue:
            q_goal = self._joints_for(robot, self.queue[0][1])
            if q_goal is not None:
                break
            self.visited.append({"psi_deg": self.queue.pop(0)[0], "skipped": "view pose out of reach"})
        if not self.queue:
            robot.servo_joints(self.q_last)
            if self.best is None:
                self.last_failure = f"no view of {len(self.visited)} gave a target with depth that fits the jaws"
            return self.best is not None
        q_goal = cast(NDArray[np.float64], q_goal)  # found before the loop ended
        dist = float(np.abs(q_goal - self.q_last).max())
        motion.tour(self.q_last, q_goal, max(0.3, MIN_JERK_PEAK_RATIO * dist / cfg.view_joint_speed_rps),
                    settle_s=cfg.view_settle_s)
        self.q_last, self.touring = q_goal, True
        robot.show(Indicator.MOVING)
        return False

    def _look(self, robot: Robot, psi: float) -> None:
        cfg = self.config
        frame = robot.camera("wrist").read()
        if not self.located:  # the first view was placed at the search point: where is the offer?
            self.located = True
            found = foreground_center(frame, table_z_m=float(self.base[2]), clip_m=cfg.depth_clip_m)
            self.object_m = found if found is not None else self.object_m
            self.queue[1:] = [(p, self._camera_at(p)) for p, _ in self.queue[1:]]
            self.visited.append({"located_m": [float(v) for v in self.object_m], "found": found is not None})
        self.see_fingers(frame)
        cands, best = self.predict(frame.rgb, frame.depth_m, frame.intrinsics, psi)
        if depth_at(frame.depth_m, *best.pixel, window_px=DEPTH_SEARCH_PX) is None and self.retries < cfg.missing_depth_retries:
            # The seed: no depth at the target (reflective, dark), move 2 cm toward it and look again.
            self.retries += 1
            self.queue[0] = (psi, closer_camera(frame, best.pixel, cfg.missing_depth_step_m))
            self.visited.append({"psi_deg": psi, "retry": "missing depth", "pixel": list(best.pixel)})
            return
        self.retries = 0
        self.queue.pop(0)
        pts = frame_points(frame, cfg.depth_clip_m)
        choice = self.choose(robot, len(self.visited), cands, frame.T_world_camera, frame.intrinsics, frame.depth_m, pts)
        self.visited.append({"psi_deg": psi, "camera_m": [float(v) for v in frame.T_world_camera.position_m],
                             "candidates": len(cands), "best_score": cands[0].score if cands else None,
                             "chosen": choice is not None})
        self.trace.append(self.visited[-1])
        if choice is not None and (self.best is None or choice.candidate.score > self.best.candidate.score):
            self.best = self.choice = choice = self.shown(choice, frame)
            self.last_perception = PerceptionSnapshot(frames=(frame,), detail=choice)

    def track(self, robot: Robot, motion: Motion) -> None:
        """Closed loop: re-predict from the wrist camera at `closed_loop_hz` (motion time) and let
        the target follow the nearest good pixel within `track_gate_m`, orientation kept."""
        cfg = self.config
        if not cfg.closed_loop or motion.clock_s + 1e-9 < self._next_frame_s:
            return
        self._next_frame_s = motion.clock_s + 1.0 / cfg.closed_loop_hz
        frame = robot.camera("wrist").read()
        cands, _ = self.predict(frame.rgb, frame.depth_m, frame.intrinsics, None)
        self.updates.append(motion.clock_s)
        choice = cast(GraspChoice, self.choice)
        followed = followed_target(cands, frame, choice.surface_m, gate_m=cfg.track_gate_m,
                                   max_step_m=cfg.track_speed_mps / cfg.closed_loop_hz)
        if followed is None:
            return
        shift, surface = followed
        self.grasp = Pose(position_m=tuple(np.asarray(self.grasp.position_m) + shift), quat_wxyz=self.grasp.quat_wxyz)
        self.choice = replace(choice, surface_m=surface)
        motion.retarget(self.grasp, start=backed_off(self.grasp, cfg.pregrasp_m))


__all__ = ["FedHANetFPP"]
