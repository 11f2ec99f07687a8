"""The dexterous five-finger handover (seed 002, Sec. V, Fig. 4, Algorithm 1) as a strategy of the
handover spine (control/handover/), which runs every shared phase and senses hold and release.

  perceive  the input module reads both cameras; the points and filter modules
            (perception.py) give the giver's hand points and the precise object
            points; a frame pair without enough object points waits for the next one
  plan      the grasp planner (`planner`: grasping/dex_planners.py; default AHG-Net with
            `model`, the shipped `ahg-sim`) predicts per point and taxonomy a
            graspable score, tcp pose and 20 joints; the approach filter drops grasps within 85 deg
            of the giver-to-robot direction (grasping/dex_filter.py, `giver_side`); the rest by
            score; each grasp in turn: skipped when the hand at its joints (or at its taxonomy's initial joints) comes
            within `collision_margin_m` of the giver's hand points (the seed's SDF check), when
            its pre-shape would sweep through what the cameras saw on the straight approach
            (grasping/dex_filter.py `sweep_penetration_m`; not in the seed), or when
            the arm reaches neither its pre-grasp (15 cm back along the approach) nor the straight
            line to it (IK); else RRT-Connect plans a joint path to the pre-grasp within 1 s
            (Robot.plan_joint_path); the third path that is not found ends the attempt
            (PlanningError: planning failure)
  approach  along the planned joint path to the pre-grasp, the hand in the taxonomy's initial
            shape, then the 15 cm straight line along the approach
  close     from the taxonomy's initial to its final joints; each finger stops where it is held
            back (a joint lags its target by `contact_lag_rad` more than the servo lags in free
            motion: the position-controlled hand's own contact sense) and then presses
            `squeeze_rad` further
  then      the spine: a 3 cm lift (`spine.lift_m`), the hold confirmed by sensing, the giver's
            release waited for, the object carried home and on to the goal

The spine's REACH moves nothing here (its goal is where the tool is): the seed's reach is the
planned joint path, which only the approach may follow (a GraspPlan has no joint path).

The seed's failure cases (Sec. VII-C) map onto the episode statuses: no path within three tries
-> planning failure; collision and penetration while approaching -> human contact (the force on
the giver passes the limit) or, when it knocks the object out, object drop; the object falls on
the way home -> object drop. Nothing seen -> perception failure; the giver never lets go because
the robot does not really hold it -> grasp failure.
"""
from __future__ import annotations

import time
from typing import Any, cast

import numpy as np

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion, PerceptionSnapshot
from handoverkit.control.motion import line_followable
from handoverkit.control.reach import reach
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.effector import EffectorKind, SetJoints
from handoverkit.core.errors import HandoverkitError, PlanningError
from handoverkit.grasping.dex_filter import filter_and_sort, with_shadow
from handoverkit.grasping.dex_planners import DEX_PLANNERS, PlannerContext, TaxonomyJoints
from handoverkit.pipelines.dexterous.config import HIGH_CAMERAS, LOW_CAMERAS, MODULES, WEIGHTS_DIR, DexterousAhgConfig
from handoverkit.pipelines.dexterous.grasp import (
    ChosenGrasp,
    finger_targets,
    object_center_m,
    rejection,
    tool_pose,
    toward_robot,
)
from handoverkit.pipelines.dexterous.perception import DexObservation, DexPerception


class DexterousAhg(HandoverStrategy):
    name = "dexterous-ahg"
    effector_kind = EffectorKind.DEXTEROUS
    approach_label = "approach"

    def __init__(self, config: DexterousAhgConfig | None = None, *, model: Any = None) -> None:
        self.config = config or DexterousAhgConfig()
        self.spine = self.config.spine
        self.model: Any = model  # tests may inject one; else loaded at start
        self.seen: DexPerception | None = None

    # ---- perception --------------------------------------------------------------------------
    def start(self, robot: Robot, task: HandoverTask) -> None:
        self.shutdown()
        cfg = self.config
        names = robot.camera_names()
        self.low = cfg.low_camera or next((c for c in LOW_CAMERAS if c in names), None)
        self.high = cfg.high_camera or next((c for c in HIGH_CAMERAS if c in names), None)
        missing = [f"{role} ({', '.join(want)})" for role, got, want in
                   (("low-precision", self.low, (cfg.low_camera,) if cfg.low_camera else LOW_CAMERAS),
                    ("high-precision", self.high, (cfg.high_camera,) if cfg.high_camera else HIGH_CAMERAS))
                   if got is None or got not in names]
        if missing:
            raise HandoverkitError(f"dexterous-ahg needs a {' and a '.join(missing)} camera; the robot has: "
                                   f"{', '.join(names) or 'none'}")
        from handoverkit.learning.dex_data.taxonomy import TAXONOMIES

        context = PlannerContext(weights=cfg.model if cfg.model.endswith(".pt") else WEIGHTS_DIR / f"{cfg.model}.pt",
                                 model=self.model, planner_weights=cfg.planner_weights, taxonomies=tuple(
                                     TaxonomyJoints(name=t.name, initial_rad=t.initial, final_rad=t.final)
                                     for t in TAXONOMIES if not cfg.taxonomies or t.name in cfg.taxonomies))
        self.planner = DEX_PLANNERS.get(cfg.planner)(context)
        self.planner.prepare()  # loads a net before the episode, not in its planning time
        self.seen = DexPerception(cfg)
        self.base_m = np.asarray(robot.base_pose().position_m, float)
        self.trace: list[Any] = []
        self.timings_s = self.seen.timings_s
        self.observation: DexObservation | None = None
        self.chosen: ChosenGrasp | None = None
        self.frames = 0  # frame pairs read before the plan
        self.last_failure = "no frame yet"
        self.last_perception = None

    def shutdown(self) -> None:
        seen, self.seen = self.seen, None
        if seen is not None:
            seen.close()

    def observe(self, robot: Robot, motion: Motion) -> bool:
        cfg = self.config
        t0 = time.perf_counter()
        low = robot.camera(cast(str, self.low)).read()  # set by start
        # The low-camera-only ablation: its frame stands in for the high camera's.
        high = low if cfg.object_cloud == "low" else robot.camera(cast(str, self.high)).read()
        self.timings_s["input"] += time.perf_counter() - t0
        self.frames += 1
        try:
            obs = cast(DexPerception, self.seen).look(low, high)  # set by start
        except HandoverkitError as exc:
            self.last_failure = str(exc)
            return False
        self.observation = obs
        self.last_perception = PerceptionSnapshot(frames=(low,) if high is low else (low, high), detail=obs)
        self.trace.append({"t_s": low.timestamp_s, "hand_points": len(obs.hand_points_m),
                           "object_points": len(obs.object_points_m), "icp_fitness": obs.icp_fitness,
                           "roi_u": list(obs.roi_u)})
        return True

    # ---- planning ------------------------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        from handoverkit.learning.dex_data.taxonomy import taxonomy

        cfg, obs = self.config, cast(DexObservation, self.observation)  # observe() returned True
        toward = toward_robot(cfg.giver_side, self.base_m, obs.object_points_m)
        t0 = time.perf_counter()
        proposed = self.planner.propose(obs.object_points_m, viewpoint_m=obs.high_camera_m, toward_robot=toward)
        self.timings_s["net"] += time.perf_counter() - t0
        if cfg.taxonomies:
            proposed = [g for g in proposed if g.taxonomy in cfg.taxonomies]
        ranked = filter_and_sort(proposed, toward, cfg.approach_filter_deg)
        counts = {"predicted": len(proposed), "after_filter": len(ranked), "collide": 0, "through_object": 0,
                  "no_ik": 0, "no_path": 0}
        q_home = robot.home_joints_rad
        # What the approach must not sweep through: every point seen of the object (the precise ones
        # leave out what lies near the giver's fingers) and of the giver's hand, with the space
        # behind them that the cameras cannot see.
        seen = np.concatenate([obs.object_points_m, obs.coarse_object_m, obs.hand_points_m])
        solid = with_shadow(seen, obs.high_camera_m, cfg.shadow_depth_m)
        failures: list[str] = []
        for rank, g in enumerate(ranked[:cfg.max_candidates]):
            tax = taxonomy(g.taxonomy)
            skip = rejection(g, tax.initial, obs.hand_points_m, solid, cfg)
            if skip is not None:
                counts[skip] += 1
                continue
            pose = tool_pose(g.position_m, g.rotation)
            pre = tool_pose(g.position_m - cfg.pregrasp_m * g.approach, g.rotation)
            reached = reach(robot, (pre,), (q_home,))
            if not reached or not line_followable(robot, pre, pose, reached.q_rad):
                counts["no_ik"] += 1
                continue
            try:
                path = robot.plan_joint_path(reached.q_rad, time_budget_s=cfg.spine.planning_budget_s, algorithm=cfg.joint_planner)
            except PlanningError as exc:
                counts["no_path"] += 1
                failures.append(str(exc))
                if counts["no_path"] >= cfg.max_planning_failures:
                    self.trace.append({"plan": counts})
                    raise PlanningError(f"no joint path to the pre-grasp of {counts['no_path']} grasps within "
                                        f"{cfg.spine.planning_budget_s:.1f} s each (last: {exc})") from None
                continue
            self.chosen = ChosenGrasp(grasp=g, pose=pose, pregrasp=pre, path_rad=path, rank=rank)
            self.trace.append({"plan": counts, "taxonomy": g.taxonomy, "score": round(g.score, 4), "rank": rank,
                               "grasp_m": [round(float(v), 4) for v in g.position_m],
                               "approach": [round(float(v), 3) for v in g.approach],
                               "toward_robot": [round(float(v), 3) for v in toward], "path_waypoints": len(path)})
            self.q_initial, self.q_final = tax.initial, tax.final
            here = robot.tool_pose()
            return GraspPlan(pregrasp=here, preshape=SetJoints(q_rad=tuple(float(v) for v in tax.initial)),
                             object_center_m=object_center_m(obs.object_points_m))
        self.trace.append({"plan": counts})
        raise PlanningError(f"no feasible grasp among {len(proposed)} proposed: {counts['after_filter']} left "
                            f"after the approach filter, {counts['collide']} collide with the giver's hand, "
                            f"{counts['through_object']} pass through the object on the approach, "
                            f"{counts['no_ik']} out of the arm's reach, {counts['no_path']} without a joint path")

    # ---- approach and closure --------------------------------------------------------------------
    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        chosen = cast(ChosenGrasp, self.chosen)  # planned before the approach
        t = self.timings_s
        motion.note(f"modules over {self.frames} frame pairs: " + ", ".join(f"{m} {t[m]:.3f} s" for m in MODULES))
        motion.note(f"grasp: {chosen.grasp.taxonomy} score {chosen.grasp.score:.3f} (rank {chosen.rank})")
        motion.start_joints(chosen.pregrasp, chosen.path_rad, self.config.joint_speed_rps)
        self.stage = "path"
        self._closing: dict[str, Any] | None = None

    def approach(self, robot: Robot, motion: Motion) -> bool:
        chosen = cast(ChosenGrasp, self.chosen)
        if self.stage == "path":
            if motion.follow():
                self.stage = "line"
                motion.start(chosen.pose, self.config.approach_speed_mps, start=chosen.pregrasp)
            return False
        return motion.follow()

    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        cfg, chosen = self.config, cast(ChosenGrasp, self.chosen)
        robot.track_tool(chosen.pose)
        if self._closing is None:
            self._closing = {"t0": motion.clock_s, "stopped": {}, "done_at": None}
        c = self._closing
        s = min(1.0, (motion.clock_s - c["t0"]) / cfg.close_duration_s)
        measured = np.asarray(robot.effector_state().joint_positions_rad, float)
        q = finger_targets(self.q_initial, self.q_final, s, measured, c["stopped"], cfg)
        robot.command_effector(SetJoints(q_rad=tuple(float(v) for v in q)))
        if c["done_at"] is None and (s >= 1.0 or len(c["stopped"]) == 5):
            c["done_at"] = motion.clock_s
            motion.note(f"closed: {len(c['stopped'])} of 5 fingers stopped on the object")
        return c["done_at"] is not None and motion.clock_s - c["done_at"] >= cfg.close_settle_s


__all__ = ["DexterousAhg"]
