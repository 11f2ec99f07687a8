"""What a pipeline saw when it planned, as one picture per pipeline family for the demo's report.

Each family draws from the `PerceptionSnapshot` its strategy left (`detail` chooses the drawer):

  soft            the chain overlay (perception/overlay.py): keypoints, hand frame, cube, mask, box
  robot-to-human  the affordance map over the object crop, the fitted source cloud and its axes,
                  the laser scan with the receiver (bench/perception_r2h.py)
  dexterous       the hand and object clouds in each camera's image, the chosen taxonomy and the
                  robot hand at the grasp (its capsules, from grasping/dex_hand_model.py)
  parallel jaw    the graspable map of every jaw angle with the chosen pixel and angle

and every family adds each frame it planned from with the plan's pre-grasp and object centre
projected into it (through the frame's own intrinsics and extrinsics). The pictures read only
what the strategy kept: nothing is perceived again and no simulator truth is drawn.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import singledispatch
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.perception_dex import dex_panels
from handoverkit.bench.perception_r2h import r2h_panels
from handoverkit.bench.picture_marks import CYAN, MAGENTA, YELLOW, jaw_line, project, row
from handoverkit.bench.visuals import titled
from handoverkit.control.handover import GraspPlan, PerceptionSnapshot
from handoverkit.core.camera import RGBDFrame
from handoverkit.pipelines.dexterous.perception import DexObservation
from handoverkit.pipelines.fed_hanet.grasp import GraspChoice
from handoverkit.pipelines.robot_to_human.perception import R2HSeen


@dataclass(frozen=True, kw_only=True)
class PerceptionPicture:
    image: NDArray[np.uint8]  # H x W x 3 RGB
    caption: str  # one markdown sentence: what is drawn and what was decided


def perception_picture(snapshot: PerceptionSnapshot, plan: GraspPlan | None, decision: Any = None) -> PerceptionPicture:
    """The picture of `snapshot` (and of `plan`, None when planning failed). `decision`: what the
    strategy chose beyond its snapshot where it keeps that apart (the dexterous `ChosenGrasp`)."""
    panels, caption = family_panels(snapshot.detail, snapshot, decision)
    panels += [plan_marks(f, plan) for f in snapshot.frames]
    where = ("; the plan's pre-grasp (magenta, its approach axis) and object centre (yellow) in each frame" if plan
             is not None else "; no plan was made from it")
    return PerceptionPicture(image=row(panels), caption=caption + where + ".")


@singledispatch
def family_panels(detail: Any, snapshot: PerceptionSnapshot, decision: Any) -> tuple[list[NDArray[np.uint8]], str]:
    """The soft pipelines (their chain result) and any strategy without a drawer of its own."""
    if snapshot.chain is not None:
        from handoverkit.perception.overlay import draw_overlay

        return ([titled(draw_overlay(snapshot.frame, snapshot.chain), f"{snapshot.frame.camera_name}: hand and object")],
                f"The {snapshot.frame.camera_name} camera: MediaPipe keypoints, the hand frame, the cube region, "
                "the object mask and points and the box on the hand plane")
    return [], f"The frames the pipeline planned from ({', '.join(f.camera_name for f in snapshot.frames)})"


@family_panels.register
def _(detail: R2HSeen, snapshot: PerceptionSnapshot, decision: Any) -> tuple[list[NDArray[np.uint8]], str]:
    return r2h_panels(detail, snapshot.frame)


@family_panels.register
def _(detail: GraspChoice, snapshot: PerceptionSnapshot, decision: Any) -> tuple[list[NDArray[np.uint8]], str]:
    c = detail.candidate
    panels: list[NDArray[np.uint8]] = []
    if detail.image is not None:
        view = detail.image.rgb.copy()
        jaw_line(view, c.pixel, c.theta_deg)
        panels.append(titled(view, f"{detail.image.camera_name}: the chosen pixel"))
    if detail.maps is not None:
        panels.append(grasp_maps(detail.maps, detail.thetas_deg, c.pixel, c.theta_deg,
                                  None if detail.image is None else detail.image.rgb))
    psi = "" if c.psi_deg is None else f", approach psi {c.psi_deg:g} deg"
    width = "" if detail.jaw_width_m is None else f", jaws {100 * detail.jaw_width_m:.1f} cm apart"
    return panels, (f"HANet's graspable probability per jaw angle on the view it chose from, the chosen pixel "
                    f"{c.pixel} at {c.theta_deg:g} deg (score {c.score:.2f}{psi}{width}), its jaw line in white")


@family_panels.register
def _(detail: DexObservation, snapshot: PerceptionSnapshot, decision: Any) -> tuple[list[NDArray[np.uint8]], str]:
    return dex_panels(detail, snapshot.frames, decision)


def grasp_maps(maps: NDArray[np.float32], thetas_deg: tuple[float, ...], pixel: tuple[int, int], theta_deg: float,
               under: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
    """The T maps in a 2-column grid, each titled with its angle, the chosen angle's framed; all on
    one colour scale (0 to the largest value of any map), over the view in grey when `under` is given."""
    import cv2

    maps = np.asarray(maps, np.float32)
    top = max(float(maps.max()), 1e-6)
    grey = None if under is None else np.repeat(under.mean(axis=2, keepdims=True), 3, axis=2)
    tiles = []
    for t, m in enumerate(maps):
        heat = cv2.applyColorMap((np.clip(m / top, 0, 1) * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)[..., ::-1]
        if grey is not None and grey.shape[:2] == heat.shape[:2]:
            heat = 0.35 * grey + 0.65 * heat
        heat = np.ascontiguousarray(heat.astype(np.uint8))
        angle = thetas_deg[t] if t < len(thetas_deg) else float("nan")
        chosen = abs(angle - theta_deg) < 1e-6
        if chosen:
            jaw_line(heat, pixel, theta_deg)
            cv2.rectangle(heat, (0, 0), (heat.shape[1] - 1, heat.shape[0] - 1), CYAN, 4)
        tiles.append(titled(heat, f"jaws at {angle:g} deg, max {float(m.max()):.2f}" + ("  (chosen)" if chosen else "")))
    if len(tiles) % 2:
        tiles.append(np.zeros_like(tiles[0]))
    grid = np.concatenate([np.concatenate(tiles[i:i + 2], axis=1) for i in range(0, len(tiles), 2)], axis=0)
    return grid


def plan_marks(frame: RGBDFrame, plan: GraspPlan | None) -> NDArray[np.uint8]:
    """The frame with the plan's object centre and pre-grasp (and 5 cm of its approach, tool z)."""
    import cv2

    img = frame.rgb.copy()
    if plan is not None:
        pre = np.asarray(plan.pregrasp.position_m, float)
        tip = pre + 0.05 * plan.pregrasp.rotation[:, 2]
        a, b, centre = project(frame, np.stack([pre, tip, np.asarray(plan.object_center_m, float)]))
        if a is not None and b is not None:
            cv2.arrowedLine(img, a, b, MAGENTA, 2, cv2.LINE_AA, tipLength=0.25)
        # the labels on opposite sides: seen along the approach the two marks nearly coincide
        for p, colour, label, (du, dv) in ((a, MAGENTA, "pre-grasp", (-88, -9)), (centre, YELLOW, "object centre", (9, 18))):
            if p is not None:
                cv2.drawMarker(img, p, colour, cv2.MARKER_CROSS, 18, 2)
                cv2.putText(img, label, (p[0] + du, p[1] + dv), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA)
    return titled(img, f"{frame.camera_name}: the plan")


__all__ = ["PerceptionPicture", "family_panels", "grasp_maps", "perception_picture", "plan_marks"]
