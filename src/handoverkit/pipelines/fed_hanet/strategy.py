"""The Fed-HANet parallel-jaw handover (seed 001, Sec. IV): what its two ways of looking share.
`fed-hanet-fpp` (fpp.py: the wrist camera visits the five approach directions) and `fed-hanet-mv`
(mv.py: the scene cameras' fused cloud re-projected to the five directions, the arm still) are
strategies of the handover spine (control/handover/), which runs every shared phase and senses
hold and release.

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

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion
from handoverkit.control.motion import CartesianMove
from handoverkit.control.reach import reach
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.geometry import Pose
from handoverkit.core.unreachable import UnreachableError
from handoverkit.perception.hand_detectors import HandDetectors
from handoverkit.pipelines.fed_hanet.config import FedHANetConfig
from handoverkit.pipelines.fed_hanet.grasp import (
    GraspChoice,
    backed_off,
    choose_in_view,
    flipped,
)
from handoverkit.pipelines.fed_hanet.perception import hand_points_m
from handoverkit.pipelines.fed_hanet.views import (
    ViewCandidate,
    predict_view,
)

DEPTH_SEARCH_PX = 4  # as learning/hanet/predict.py: a pixel takes valid depth from this near

__all__ = ["DEPTH_SEARCH_PX", "FedHANetBase"]

class FedHANetBase(HandoverStrategy):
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
        self.hand_m = np.zeros((0, 3))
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
    # the giver's finger points seen so far (config.avoid_hand; replaced, never changed in place)
    hand_m: NDArray[np.float64] = np.zeros((0, 3))
    detectors: HandDetectors | None = None  # MediaPipe's, built when first asked

    def choose(self, robot: Robot, view: int, cands: list[ViewCandidate], T_world_camera: Pose, k: CameraIntrinsics,
               depth: NDArray[Any], points_m: NDArray[np.float64]) -> GraspChoice | None:
        """The best candidate of a view that has depth, fits between the jaws and keeps them off the
        giver's fingers seen so far (grasp.py choose_in_view)."""
        cfg = self.config
        seen = len(self.hand_m) > 0
        return choose_in_view(view, cands, T_world_camera, k, depth, points_m, aperture_m=robot.effector.max_aperture_m,
                              grasp_depth_m=cfg.grasp_depth_m, jaw_clearance_m=cfg.jaw_clearance_m,
                              hand_m=self.hand_m if cfg.avoid_hand else None, approach_m=cfg.pregrasp_m,
                              hand_clearance_m=cfg.hand_clearance_m,
                              base_m=np.asarray(robot.base_pose().position_m) if seen else None,
                              # where the reach starts: home (MV), or about where the tour ends (FPP: this view)
                              reach_from_m=np.asarray(robot.tool_pose().position_m) if seen else None)

    def see_fingers(self, frame: RGBDFrame) -> None:
        """Add the giver's fingers MediaPipe finds in `frame` (lifted by its depth) to `hand_m`."""
        if not self.config.avoid_hand:
            return
        if self.detectors is None:
            self.detectors = HandDetectors(tracking=False)
        hands = self.detectors.detect_single(frame.rgb)
        if hands:
            self.hand_m = np.concatenate([self.hand_m, hand_points_m(frame, [h.keypoints_px for h in hands])])

    def shutdown(self) -> None:
        detectors, self.detectors = self.detectors, None
        if detectors is not None:
            detectors.close()

    def toward_user(self, object_m: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(object_m) - self.base

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        choice = cast(GraspChoice, self.choice)  # observe() returned True only with a choice
        cfg = self.config
        q_home = robot.home_joints_rad
        aperture = robot.effector.max_aperture_m
        # the jaws' width is linear in the closure (the simulated jaw and the Franka driver alike)
        open_jaws = SetClosure(closure=0.0 if choice.opening_m is None else float(np.clip(1 - choice.opening_m / aperture, 0, 1)))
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

