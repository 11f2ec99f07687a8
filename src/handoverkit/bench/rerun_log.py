"""Rerun recordings (.rrd) of episodes and perception, to scrub through in the rerun viewer.

`RerunLogger` writes one recording file: camera images with their pinhole and pose, depth as an
image and as a world point cloud, the perception chain's keypoints, hand frame and plane, object
points and box, grasp candidates with their scores, the robot's tool path and the forces, all on
the `sim_time` timeline (simulated seconds). `EpisodeRerun` is an `on_step` hook for
`bench.episode.run_episode` that feeds it while an episode runs. docs/viewer.md lists the entity
paths. rerun-sdk is an optional extra (`pip install 'handoverkit[viewer]'`), imported only here.

rerun-sdk 0.23 runs with numpy 1.26 (the mediapipe pin) as long as it is given plain numpy
arrays: its datatype classes (`rr.Quaternion`, `rr.ClassDescription`'s keypoint pairs, bare ints
for ids) convert through `np.asarray(..., copy=...)`, which numpy 1 lacks, and are dropped with a
RerunWarning. So every value below is an array or a list of numbers.
"""
from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.oracle_robot import GroundTruthBaseline
from handoverkit.bench.recording import IMAGE_PERIOD_S, STEP_PERIOD_S, CameraWatch, Every, PolicyWatch, recording_paths
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import HandoverkitError
from handoverkit.core.geometry import Pose

if TYPE_CHECKING:
    from handoverkit.bench.episode import EpisodeJob
    from handoverkit.control.robots.base import Robot
    from handoverkit.core.outcomes import EpisodeOutcome
    from handoverkit.perception.chain import ChainResult
    from handoverkit.sim.world import SimWorld

TIMELINE = "sim_time"  # simulated seconds
PATH_MIN_STEP_M = 0.003  # the tool path grows by a point once the tool has moved this far
MAX_CLOUD_POINTS = 30_000  # a frame's depth cloud is subsampled to at most this many points
MAX_GRASPS = 100  # grasp candidates drawn (best first)
JPEG_QUALITY = 85
GRASP_ARROW_M = 0.08  # a grasp is drawn as an arrow along its approach, ending at the tool centre point
HAND_AXIS_M = 0.06
HAND_PLANE_HALF_M = 0.06
# MediaPipe's 21 hand keypoints as polylines: thumb, four fingers from the wrist / knuckles, the palm.
HAND_STRIPS = ((0, 1, 2, 3, 4), (0, 5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (0, 17, 18, 19, 20),
               (5, 9, 13, 17))
AXIS_COLORS = np.array([[230, 40, 40], [40, 200, 40], [40, 90, 230]], dtype=np.uint8)  # x, y, z
FORCE_COLORS = {"human_contact_n": (198, 40, 40), "grip_n": (46, 125, 50), "wrist_n": (85, 85, 85)}


def _rerun() -> Any:
    """The rerun module, imported on first use (an optional extra)."""
    try:
        return importlib.import_module("rerun")
    except ImportError as exc:
        raise HandoverkitError("rerun recordings need rerun-sdk: install the extra: pip install 'handoverkit[viewer]'") from exc


def _xyzw(pose: Pose) -> NDArray[np.float64]:
    w, x, y, z = pose.quat_wxyz
    return np.array([x, y, z, w])


def _score_colors(scores: NDArray[np.float64]) -> NDArray[np.uint8]:
    """Red (worst) to green (best), scaled to the scores' range."""
    s = np.nan_to_num(scores, nan=0.0)
    span = float(s.max() - s.min()) if len(s) else 0.0
    k = (s - s.min()) / span if span > 1e-12 else np.ones_like(s)
    return np.stack([255 * (1 - k), 60 + 170 * k, 40 * np.ones_like(k)], axis=1).astype(np.uint8)


class RerunLogger:
    """One .rrd recording file. Every `log_*` takes the simulated time `t_s` it belongs to (a frame's
    own timestamp by default) and logs on the `sim_time` timeline; `close()` flushes the file."""

    def __init__(self, path: str | Path, *, application_id: str = "handoverkit", name: str | None = None) -> None:
        self.rr = rr = _rerun()
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(application_id)
        self.rec.save(str(self.path))
        if name:
            self.rec.send_recording_name(name)
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # the simulator's world: z up
        self.tool_path: list[NDArray[np.float64]] = []
        self._styled: set[str] = set()
        self._closed = False

    def set_time(self, t_s: float) -> None:
        self.rec.set_time(TIMELINE, duration=float(t_s))

    # ---- cameras ----------------------------------------------------------------------------
    def log_frame(self, frame: RGBDFrame, name: str | None = None, *, depth: bool = True, t_s: float | None = None) -> None:
        """`world/cameras/NAME`: the optical frame's pose; `.../image`: the pinhole and the colour
        image (JPEG); with `depth`, `.../image/depth` (millimetres, 0: no reading) and `world/points/NAME`, the depth
        pixels as a coloured point cloud in the world (subsampled)."""
        rr, name = self.rr, name or frame.camera_name
        self.set_time(frame.timestamp_s if t_s is None else t_s)
        k, T = frame.intrinsics, frame.T_world_camera
        self.rec.log(f"world/cameras/{name}", rr.Transform3D(translation=np.asarray(T.position_m), mat3x3=T.rotation))
        self.rec.log(f"world/cameras/{name}/image",
                     rr.Pinhole(image_from_camera=k.matrix, resolution=[k.width_px, k.height_px],
                                camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=0.15))
        self.rec.log(f"world/cameras/{name}/image", rr.Image(np.ascontiguousarray(frame.rgb)).compress(jpeg_quality=JPEG_QUALITY))
        if not depth:
            return
        depth_mm = np.round(1000 * np.nan_to_num(frame.depth_m, nan=0.0, posinf=0.0)).clip(0, 65535).astype(np.uint16)
        self.rec.log(f"world/cameras/{name}/image/depth", rr.DepthImage(depth_mm, meter=1000.0))  # millimetres, as a D435 sends
        from handoverkit.perception.pointcloud import cloud_from_frame

        cloud = cloud_from_frame(frame, in_world=True)
        step = max(1, math.ceil(len(cloud) / MAX_CLOUD_POINTS))
        self.rec.log(f"world/points/{name}", rr.Points3D(cloud.points_m[::step], radii=0.002,
                                                         colors=None if cloud.colors_rgb is None else cloud.colors_rgb[::step]))

    # ---- perception -------------------------------------------------------------------------
    def log_perception(self, frame: RGBDFrame, result: ChainResult, *, t_s: float | None = None) -> None:
        """What the perception chain found on `frame`: keypoints (and the object mask) on the
        camera's image, and in the world the hand frame (arrows), the hand plane, the hand's 3D
        keypoints, the object points and the box; `perception/status` says how far it got."""
        rr, cam = self.rr, f"world/cameras/{frame.camera_name}/image"
        self.set_time(frame.timestamp_s if t_s is None else t_s)
        T = frame.T_world_camera
        det = result.detection
        if det is not None:
            kp = np.asarray(det.keypoints_px, dtype=np.float64)
            self.rec.log(f"{cam}/keypoints", rr.Points2D(kp, radii=3.0, colors=[[255, 200, 0]],
                                                         keypoint_ids=np.arange(len(kp), dtype=np.uint16)))
            self.rec.log(f"{cam}/skeleton", rr.LineStrips2D([kp[list(s)] for s in HAND_STRIPS], radii=1.0,
                                                            colors=[[255, 255, 255]]))
        if result.object_mask is not None:
            self.rec.log(f"{cam}/object_mask", rr.SegmentationImage(result.object_mask.astype(np.uint8), opacity=0.4))
        hand = result.hand_world(T)
        if hand is not None and result.hand is not None:
            R, p = hand.rotation, np.asarray(hand.position_m)
            self.rec.log("world/perception/hand", rr.Arrows3D(origins=np.tile(p, (3, 1)), vectors=HAND_AXIS_M * R.T,
                                                              colors=AXIS_COLORS, radii=0.002,
                                                              labels=["hand x", "hand y", "hand normal"]))
            self.rec.log("world/perception/hand/plane",
                         rr.Boxes3D(centers=[p], half_sizes=[[HAND_PLANE_HALF_M, HAND_PLANE_HALF_M, 0.0005]],
                                    quaternions=[_xyzw(hand)], colors=[[255, 180, 120, 90]],
                                    fill_mode=rr.components.FillMode.Solid))
            h = result.hand
            kps = T.transform_points(h.keypoints_camera_m[h.keypoint_valid])
            inlier = h.plane_inlier[h.keypoint_valid]
            self.rec.log("world/perception/hand/keypoints",
                         rr.Points3D(kps, radii=0.004, colors=np.where(inlier[:, None], [[255, 200, 0]], [[150, 150, 150]]).astype(np.uint8)))
        pts = result.object_points_world(T)
        if pts is not None:
            colors = result.object_points.colors_rgb if result.object_points is not None else None
            self.rec.log("world/perception/object/points", rr.Points3D(pts, radii=0.0025,
                                                                       colors=colors if colors is not None else [[0, 170, 255]]))
        box = result.box_world(T)
        if box is not None:
            q = _xyzw(box.pose)
            self.rec.log("world/perception/object/box",
                         rr.Boxes3D(centers=[box.center_m], half_sizes=[0.5 * box.extent_m], quaternions=[q],
                                    colors=[[0, 200, 255]], radii=0.002,
                                    labels=["box " + " x ".join(f"{100 * e:.1f}" for e in box.extent_m) + " cm"]))
        failure = result.failure
        text = "box found" if failure is None else f"stopped at {failure[0]}: {failure[1]}"
        ms = result.timings_ms.get("total")
        self.rec.log("perception/status", rr.TextLog(text + (f" ({ms:.0f} ms)" if ms is not None else ""),
                                                     level="INFO" if result.ok else "WARN"))

    # ---- grasps, the robot, forces ----------------------------------------------------------
    def log_grasps(self, poses: Sequence[Pose], scores: Sequence[float], *, t_s: float | None = None,
                   entity: str = "world/grasps", labels: Sequence[str] | None = None) -> None:
        """Grasp candidates as arrows along their approach (tool z) ending at the tool centre point,
        coloured red (worst) to green (best) and labelled with their scores (also the `score` column;
        NaN where a pipeline's plan has none)."""
        rr = self.rr
        if t_s is not None:
            self.set_time(t_s)
        if not poses:
            self.rec.log(entity, rr.Clear(recursive=False))
            return
        s = np.asarray(scores, dtype=np.float64)
        tips = np.array([p.position_m for p in poses])
        z = np.array([p.rotation[:, 2] for p in poses])
        self.rec.log(entity, rr.Arrows3D(origins=tips - GRASP_ARROW_M * z, vectors=GRASP_ARROW_M * z, radii=0.0015,
                                         colors=_score_colors(s), labels=list(labels) if labels is not None else [f"{v:.3f}" for v in s],
                                         show_labels=False),
                     rr.AnyValues(score=s))

    def log_step(self, t_s: float, tool_pose: Pose, forces: Mapping[str, float]) -> None:
        """The tool frame (`world/robot/tool`), its path so far (`world/robot/tool_path`, a line
        strip that grows by a point once the tool moved `PATH_MIN_STEP_M`) and each force as a
        scalar `forces/KEY` (newtons)."""
        rr = self.rr
        self.set_time(t_s)
        p = np.asarray(tool_pose.position_m)
        self.rec.log("world/robot/tool", rr.Transform3D(translation=p, mat3x3=tool_pose.rotation, axis_length=0.05))
        if not self.tool_path or np.linalg.norm(p - self.tool_path[-1]) >= PATH_MIN_STEP_M:
            self.tool_path.append(p)
            if len(self.tool_path) >= 2:
                self.rec.log("world/robot/tool_path", rr.LineStrips3D([np.array(self.tool_path)], radii=0.002,
                                                                      colors=[[255, 140, 0]]))
        for key, value in forces.items():
            if key not in self._styled:
                self._styled.add(key)
                self.rec.log(f"forces/{key}", rr.SeriesLines(names=[key], colors=[FORCE_COLORS.get(key, (120, 60, 200))]),
                             static=True)
            self.rec.log(f"forces/{key}", rr.Scalars(np.array([float(value)])))

    def log_event(self, t_s: float, text: str, level: str = "INFO") -> None:
        self.set_time(t_s)
        self.rec.log("events", self.rr.TextLog(text, level=level))

    def log_outcome(self, outcome: EpisodeOutcome) -> None:
        ok = outcome.status.value == "success"
        self.log_event(outcome.timings.sim_time_s, f"{outcome.episode_id}: {outcome.status.value} ({outcome.reason})",
                       "INFO" if ok else "WARN")

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.rec.flush()
            self.rec.disconnect()

    def __enter__(self) -> RerunLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class EpisodeRerun:
    """An `on_step` hook for `run_episode`: the tool pose and forces every `STEP_PERIOD_S`, the
    `camera` image every `IMAGE_PERIOD_S`, the phases as events, and from the policy (`policy()`
    returns it, or None before it is built): its perception (the frames, their depth clouds, the chain result)
    whenever `last_perception` changes, and its grasps once it has planned (the plan's pregrasp;
    for the ground-truth oracle also every candidate it chose from, with scores). As an
    `EpisodeRecording` (bench/recording.py) it leaves the robot as it is and `close` logs the outcome."""

    def __init__(self, logger: RerunLogger, policy: Callable[[], Any] | None = None, *, camera: str | None = "overview",
                 step_period_s: float = STEP_PERIOD_S, image_period_s: float = IMAGE_PERIOD_S) -> None:
        self.logger, self.policy = logger, policy
        self._steps, self._camera = Every(step_period_s), CameraWatch(camera, image_period_s)
        self._watch = PolicyWatch()

    def __call__(self, world: SimWorld) -> None:
        log, t = self.logger, world.time_s
        if self._steps.due(t):
            log.log_step(t, world.tcp_pose(), {"human_contact_n": world.human_contact_force_n(),
                                               "grip_n": world.grasp_contacts()[1],
                                               "wrist_n": float(np.linalg.norm(world.wrist_force_world_n()))})
        frame = self._camera.frame(world)
        if frame is not None:
            log.log_frame(frame, depth=False)
        policy = self.policy() if self.policy is not None else None
        if policy is None:
            return
        news = self._watch.poll(policy)
        if news.phase is not None:
            log.log_event(t, f"phase {news.phase}")
        if news.perception is not None:
            for frame in news.perception.frames:
                log.log_frame(frame)
            if news.perception.chain is not None:  # the soft pipelines' hand and box on the main frame
                log.log_perception(news.perception.frame, news.perception.chain)
        if news.plan is not None:
            self._log_plan(world, policy, news.plan, t)

    on_step = __call__

    def on_robot(self, robot: Robot) -> Robot:
        return robot

    def close(self, outcome: EpisodeOutcome | None) -> None:
        if outcome is not None:
            self.logger.log_outcome(outcome)
        self.logger.close()

    def _log_plan(self, world: SimWorld, policy: Any, plan: Any, t: float) -> None:
        log = self.logger
        log.log_grasps([plan.pregrasp], [math.nan], t_s=t, entity="world/grasps/plan", labels=["planned pregrasp"])
        strategy = getattr(policy, "strategy", None)
        if isinstance(strategy, GroundTruthBaseline):  # the oracle: the candidates it chose from
            from handoverkit.bench.oracle_grasp import grasp_candidates

            cands = grasp_candidates(world)[:MAX_GRASPS]
            log.log_grasps([c.grasp for c in cands], [c.score for c in cands], t_s=t)
            chosen = getattr(strategy, "cand", None)
            if chosen is not None:
                log.log_grasps([chosen.grasp], [chosen.score], t_s=t, entity="world/grasps/chosen")


def rerun_paths(path: str | Path, jobs: Sequence[EpisodeJob]) -> list[Path]:
    """One recording per episode: `path` itself for a single episode, otherwise
    `STEM_SCENE_OBJECT_SEED.rrd` beside it."""
    return recording_paths(path, jobs, ".rrd")


def check_rerun(path: Path) -> None:
    """Before any episode runs: rerun-sdk is installed (`path` is made when the recording opens)."""
    _rerun()


def record_perception(path: str | Path, frame: RGBDFrame, result: ChainResult, name: str | None = None) -> None:
    """One frame and what the perception chain found on it (`handoverkit perceive --rerun`)."""
    with RerunLogger(path, name=name) as logger:
        logger.log_frame(frame)
        logger.log_perception(frame, result)


__all__ = ["EpisodeRerun", "RerunLogger", "check_rerun", "record_perception", "rerun_paths"]
