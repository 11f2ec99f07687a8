"""The Fed-HANet parallel-jaw handover (seed 001, Sec. IV), two ways to look: `fed-hanet-fpp`
(the wrist camera visits the five approach directions) and `fed-hanet-mv` (the scene cameras'
fused cloud re-projected to the five directions, the arm still), as strategies of the handover
spine (control/handover/), which runs every shared phase and senses hold and release.

  perceive  views at psi in (0, 22.5, 45, 67.5, 90) deg around the object (90: facing the user);
            HANet's four orientation maps per view; the target is the highest-scoring pixel over
            all views whose depth is valid and whose jaw width (from the points) fits the jaws:
            large objects are taken by their narrow side. Missing depth at the best pixel (FPP):
            the camera moves 2 cm toward it and looks again.
  plan      the 6-DoF grasp from the pixel, its depth and theta (approach along the camera ray);
            the pre-grasp 4 cm before it; out of reach (IK, or beyond the seed's 60 cm from home):
            UnreachableError with the closest reachable pose, so the spine's HAND_IN waits there,
            jaws open, indicator orange, for the person to put the object in
  approach  slowly the last 4 cm along the tool axis; FPP closed loop: the wrist camera re-predicts
            at `closed_loop_hz` and the target follows the hand until the jaws are near
  close     the jaws close; the spine confirms the hold, waits for the release and goes home

Indicators (robots/base.py Indicator): READY green while looking still, MOVING red while the
arm moves, WAITING_FOR_HUMAN orange in hand-in mode and while the giver lets go (the spine).
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion, PerceptionSnapshot
from handoverkit.control.motion import MIN_JERK_PEAK_RATIO, CartesianMove
from handoverkit.control.reach import reach
from handoverkit.control.robots.base import HandoverTask, Indicator, Robot
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.errors import PerceptionError
from handoverkit.core.geometry import Pose
from handoverkit.core.unreachable import UnreachableError
from handoverkit.pipelines.fed_hanet.config import FedHANetConfig, FedHANetFPPConfig
from handoverkit.pipelines.fed_hanet.grasp import (
    GraspChoice,
    backed_off,
    choose_in_view,
    closer_camera,
    flipped,
    followed_target,
)
from handoverkit.pipelines.fed_hanet.perception import frame_points, offered_cloud, virtual_intrinsics
from handoverkit.pipelines.fed_hanet.views import (
    ViewCandidate,
    depth_at,
    foreground_center,
    predict_view,
    render_view,
    view_pose,
)

DEPTH_SEARCH_PX = 4  # as learning/hanet/predict.py: a pixel takes valid depth from this near

__all__ = ["FedHANetFPP", "FedHANetMV"]

class _FedHANet(HandoverStrategy):
    """Inference, the grasp choice, planning, approach and closure; subclasses look."""

    effector_kind = EffectorKind.PARALLEL_JAW
    config_class: type[FedHANetConfig] = FedHANetConfig

    def __init__(self, config: FedHANetConfig | None = None, *, model: Any = None) -> None:
        self.config = config or self.config_class()
        self.spine = self.config.spine
        self._given_model = model  # tests inject an untrained net; else the shipped weights load at start
        self.model: Any = model

    def start(self, robot: Robot, task: HandoverTask) -> None:
        if self.model is None:
            import torch

            from handoverkit.learning.hanet.predict import load_model

            torch.set_num_threads(1)  # the control loop shares the CPU
            self.model = load_model(self.config.weights)
        self.task = task
        self.trace: list[Any] = []
        self.last_failure = "no view yet"
        self.last_perception = None
        self.views: list[dict[str, Any]] = []  # per view: psi, camera pose, candidates, timing
        self.choice: GraspChoice | None = None
        self.frozen: Pose | None = None
        self.base = np.asarray(robot.base_pose().position_m)
        self.home_tcp = np.asarray(robot.tool_pose().position_m)
        self.home_quat = robot.tool_pose().quat_wxyz

    def predict(self, rgb: NDArray[np.uint8], depth: NDArray[Any], k: CameraIntrinsics,
                psi: float | None) -> tuple[list[ViewCandidate], ViewCandidate]:
        """Candidates with depth, best first, and the best pixel of all (see predict_view)."""
        from handoverkit.learning.hanet.predict import graspable_maps

        t0 = time.perf_counter()
        self.maps = graspable_maps(self.model, rgb, np.asarray(depth, np.float32))  # kept for the chosen view's report
        out = predict_view(self.model, rgb, depth, k, top_k=self.config.top_k,
                           min_separation_px=self.config.min_separation_px, psi_deg=psi, maps=self.maps)
        self.infer_s.append(time.perf_counter() - t0)
        return out

    def shown(self, choice: GraspChoice, image: RGBDFrame) -> GraspChoice:
        """`choice` with its view and the maps of the last prediction (on that view), for reports."""
        return replace(choice, image=image, maps=self.maps, thetas_deg=tuple(float(t) for t in self.model.config.thetas_deg))

    infer_s: list[float]
    maps: NDArray[np.float32] | None = None  # the last prediction's graspable maps

    def choose(self, robot: Robot, view: int, cands: list[ViewCandidate], T_world_camera: Pose, k: CameraIntrinsics,
               depth: NDArray[Any], points_m: NDArray[np.float64]) -> GraspChoice | None:
        """The best candidate of a view that has depth and fits between the jaws (grasp.py choose_in_view)."""
        cfg = self.config
        return choose_in_view(view, cands, T_world_camera, k, depth, points_m, aperture_m=robot.effector.max_aperture_m,
                              grasp_depth_m=cfg.grasp_depth_m, jaw_clearance_m=cfg.jaw_clearance_m)

    def toward_user(self, object_m: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(object_m) - self.base

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        choice = cast(GraspChoice, self.choice)  # observe() returned True only with a choice
        cfg = self.config
        q_home = robot.home_joints_rad
        open_jaws = SetClosure(closure=0.0)
        for grasp in (choice.grasp, flipped(choice.grasp)):  # the jaws are symmetric: half a turn about z is the same grasp
            pre = backed_off(grasp, cfg.pregrasp_m)
            far = float(np.linalg.norm(np.asarray(grasp.position_m) - self.home_tcp)) > cfg.max_reach_from_home_m
            if far or not reach(robot, (pre, grasp), (q_home,)):
                continue
            self.grasp = grasp
            self.trace.append({"grasp_m": list(grasp.position_m), "pregrasp_m": list(pre.position_m),
                               "psi_deg": choice.candidate.psi_deg, "theta_deg": choice.candidate.theta_deg,
                               "score": choice.candidate.score, "jaw_width_m": choice.jaw_width_m})
            return GraspPlan(pregrasp=pre, preshape=open_jaws, object_center_m=cast(Any, tuple(choice.surface_m)))
        closest = self._closest_reachable(robot, choice.grasp)
        self.grasp = closest or choice.grasp
        where = np.round(choice.grasp.position_m, 3).tolist()
        raise UnreachableError(f"the target at {where} is out of reach (IK, or over {cfg.max_reach_from_home_m:.2f} m "
                               "from home)", closest=closest, preshape=open_jaws if closest else None)

    def _closest_reachable(self, robot: Robot, grasp: Pose) -> Pose | None:
        """The seed's hand-in pose: the nearest reachable pose on the line from the target back to
        the home position, with the grasp's orientation (else the home orientation)."""
        target = np.asarray(grasp.position_m)
        steps = np.arange(0.0, float(np.linalg.norm(target - self.home_tcp)) + 1e-9, 0.02)
        for quat in (grasp.quat_wxyz, self.home_quat):
            for s in steps:
                p = target + (self.home_tcp - target) * s / max(steps[-1], 1e-9)
                pose = Pose(position_m=tuple(p), quat_wxyz=quat)
                if (np.linalg.norm(p - self.home_tcp) <= self.config.max_reach_from_home_m
                        and reach(robot, (pose,), (robot.home_joints_rad,))):
                    return pose
        return None

    home_quat: tuple[float, float, float, float]
    grasp: Pose

    # ---- approach and closure -----------------------------------------------------------------
    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        motion.move = None
        self.frozen = None
        self._next_frame_s = 0.0
        self.updates: list[float] = []  # motion-clock times of closed-loop re-predictions

    def approach(self, robot: Robot, motion: Motion) -> bool:
        """Along the tool axis at the slow speed to the grasp; `track` may move the target."""
        cfg = self.config
        if motion.move is None:
            motion.start(self.grasp, cfg.approach_speed_mps, start=backed_off(self.grasp, cfg.pregrasp_m))
        move = cast(CartesianMove, motion.move)
        left = float(np.linalg.norm(np.subtract(move.pose_at(motion.clock_s).position_m, self.grasp.position_m)))
        if self.frozen is None and left < cfg.freeze_within_m:
            self.frozen = self.grasp
            motion.note(f"target frozen {left * 100:.1f} cm before the grasp")
        if self.frozen is None:
            self.track(robot, motion)
        move = cast(CartesianMove, motion.move)  # `track` may have retargeted it
        robot.track_tool(move.pose_at(motion.clock_s))
        if move.done(motion.clock_s) and motion.clock_s - move.t0_s > move.duration_s + 0.1:
            self.frozen = self.frozen or self.grasp
            return True
        return False

    def track(self, robot: Robot, motion: Motion) -> None:
        """Open loop by default: the target stays where it was planned."""

    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        if self.frozen is None:  # hand-in: close where the arm waits
            self.frozen = robot.tool_pose()
        robot.command_effector(SetClosure(closure=1.0))
        robot.track_tool(self.frozen)
        return True


class FedHANetFPP(_FedHANet):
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


class FedHANetMV(_FedHANet):
    """Multi-view: the scene cameras' fused cloud re-projected to the five directions, arm still."""

    name = "fed-hanet-mv"

    def start(self, robot: Robot, task: HandoverTask) -> None:
        super().start(robot, task)
        missing = [c for c in self.config.scene_cameras if c not in robot.camera_names()]
        if missing:
            raise PerceptionError(f"fed-hanet-mv needs the scene cameras {', '.join(self.config.scene_cameras)}; missing "
                                  f"{', '.join(missing)} (the robot has {', '.join(robot.camera_names())})")
        self.infer_s = []
        self.view_width = self.config.view_width_px
        self.view_k = virtual_intrinsics(self.view_width)

    def observe(self, robot: Robot, motion: Motion) -> bool:
        cfg = self.config
        frames = [robot.camera(c).read() for c in cfg.scene_cameras]
        try:
            offer = offered_cloud(frames, self.base, np.asarray(cfg.search_point_m), cfg.depth_clip_m)
        except PerceptionError as exc:
            self.last_failure = str(exc)
            return False
        pts, cols, obj = offer.points_m, offer.colors, offer.object_m
        best: GraspChoice | None = None
        self.views = []
        for i, psi in enumerate(cfg.psi_deg):
            cam = view_pose(obj, psi, self.toward_user(obj), distance_m=cfg.view_distance_m, elevation_deg=cfg.view_elevation_deg)
            t0 = time.perf_counter()
            rgb, depth = render_view(pts, cols, cam, self.view_k)
            render_s = time.perf_counter() - t0
            cands, _ = self.predict(rgb, depth, self.view_k, psi)
            # Missing depth cannot be fixed by moving a scene camera: the next-best pixel is taken.
            choice = self.choose(robot, i, cands, cam, self.view_k, depth, pts)
            self.views.append({"psi_deg": psi, "camera_m": [float(v) for v in cam.position_m], "candidates": len(cands),
                               "best_score": cands[0].score if cands else None, "chosen": choice is not None,
                               "render_s": round(render_s, 4), "valid_px": int((depth > 0).sum())})
            if choice is not None and (best is None or choice.candidate.score > best.candidate.score):
                best = choice = self.shown(choice, RGBDFrame(rgb=rgb, depth_m=np.asarray(depth, np.float32), intrinsics=self.view_k,
                                                             T_world_camera=cam, camera_name=f"virtual view psi {psi:g} deg"))
                self.last_perception = PerceptionSnapshot(frames=tuple(frames), detail=choice)
        self.trace.extend(self.views)
        if best is None:
            self.last_failure = f"no virtual view of {len(cfg.psi_deg)} gave a target with depth that fits the jaws"
            return False
        self.choice = best
        return True

