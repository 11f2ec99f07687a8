"""`fed-hanet-mv`: the scene cameras' fused cloud re-projected to the seed's five approach
directions (virtual views, as HA-MultiView), the arm still while it looks."""
from __future__ import annotations

import time

import numpy as np

from handoverkit.control.handover import Motion, PerceptionSnapshot
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import PerceptionError
from handoverkit.pipelines.fed_hanet.grasp import GraspChoice
from handoverkit.pipelines.fed_hanet.perception import offered_cloud, virtual_intrinsics
from handoverkit.pipelines.fed_hanet.strategy import FedHANetBase
from handoverkit.pipelines.fed_hanet.views import render_view, view_pose


class FedHANetMV(FedHANetBase):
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
        self.hand_m = np.zeros((0, 3))  # the fingers of this look only: the hand may have moved
        for frame in frames:
            self.see_fingers(frame)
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


__all__ = ["FedHANetMV"]
