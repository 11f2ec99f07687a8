"""The dexterous pipeline's picture panels: in each camera's image (zoomed on them) the giver's hand points, the
coarse and precise object points, the low camera's boxes and region of interest, and the robot
hand at the chosen grasp (its capsules and palm at the predicted joints, tcp axes, approach)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.picture_marks import CYAN, MAGENTA, ORANGE, WHITE, YELLOW, dots, fit_height, project
from handoverkit.bench.visuals import titled
from handoverkit.core.camera import RGBDFrame
from handoverkit.grasping.dex_hand_model import hand_shape
from handoverkit.pipelines.dexterous.grasp import ChosenGrasp
from handoverkit.pipelines.dexterous.perception import DexObservation

LEGEND = ((ORANGE, "giver's hand points"), (YELLOW, "coarse object points"), (CYAN, "precise object points (FPS)"),
          (MAGENTA, "robot hand at the grasp"))


def dex_panels(obs: DexObservation, frames: Sequence[RGBDFrame], decision: Any) -> tuple[list[NDArray[np.uint8]], str]:
    chosen = decision if isinstance(decision, ChosenGrasp) else None
    panels = [clouds_in(frame, obs, chosen, boxes=k == 0) for k, frame in enumerate(frames)]
    if chosen is None:
        what = "no grasp was chosen from them"
    else:
        g = chosen.grasp
        what = (f"the chosen grasp: taxonomy **{g.taxonomy}**, score {g.score:.2f} (rank {chosen.rank}), tcp at "
                f"{np.round(g.position_m, 3).tolist()} m approaching along {np.round(g.approach, 2).tolist()}, the "
                "robot hand drawn at its 20 predicted joints (magenta) with the tcp axes (x red, y green, z blue) and "
                "the straight approach from its pre-grasp (the circle). The plan's own pre-grasp is the tool where "
                "it planned: the dexterous reach is the joint path to that pre-grasp")
    icp = "no ICP correction" if obs.icp_fitness is None else f"ICP fitness {obs.icp_fitness:.2f}"
    return panels, (f"The {' and '.join(f.camera_name for f in frames)} cameras: {len(obs.hand_points_m)} hand points, "
                    f"{len(obs.coarse_object_m)} coarse and {len(obs.object_points_m)} precise object points ({icp}); "
                    f"the low camera's hand box, object box and region of interest; {what}")


def clouds_in(frame: RGBDFrame, obs: DexObservation, chosen: ChosenGrasp | None, *, boxes: bool) -> NDArray[np.uint8]:
    import cv2

    img = (0.6 * frame.rgb).astype(np.uint8)  # darkened: the dots read over a bright hand
    dots(img, frame, obs.hand_points_m, ORANGE)
    dots(img, frame, obs.coarse_object_m, YELLOW)
    for p in project(frame, obs.object_points_m):
        if p is not None:
            cv2.circle(img, p, 2, CYAN, -1)
    if boxes:  # the boxes and the region are pixels of the low camera
        for b, colour in ((obs.hand_box, ORANGE), (obs.object_box, YELLOW)):
            cv2.rectangle(img, (b.u0, b.v0), (b.u1 - 1, b.v1 - 1), colour, 1)
        for u in obs.roi_u:
            cv2.line(img, (u, 0), (u, img.shape[0] - 1), WHITE, 1)
    if chosen is not None:
        robot_hand(img, frame, chosen)
    img = fit_height(_around(img, frame, obs, chosen))  # the clouds fill a few per cent of the frame: zoomed in
    for k, (colour, text) in enumerate(LEGEND):
        y = 16 + 15 * k
        cv2.rectangle(img, (6, y - 9), (15, y), colour, -1)
        cv2.putText(img, text, (20, y), cv2.FONT_HERSHEY_SIMPLEX, 0.4, WHITE, 1, cv2.LINE_AA)
    return titled(img, f"{frame.camera_name}: clouds" + ("" if chosen is None else f", grasp {chosen.grasp.taxonomy}"))


def _around(img: NDArray[np.uint8], frame: RGBDFrame, obs: DexObservation, chosen: ChosenGrasp | None,
            min_px: int = 200) -> NDArray[np.uint8]:
    """The part of the image around the clouds (and the grasp's pre-grasp), padded by half its size."""
    pts = [obs.hand_points_m, obs.object_points_m]
    if chosen is not None:
        pts.append(np.asarray(chosen.pregrasp.position_m, float)[None])
    px = np.array([p for p in project(frame, np.vstack(pts)) if p is not None], float).reshape(-1, 2)
    h, w = img.shape[:2]
    if len(px) == 0:
        return img
    lo, hi = px.min(axis=0), px.max(axis=0)
    half = max(min_px / 2, 0.75 * float((hi - lo).max()))
    cu, cv = (lo + hi) / 2
    u0, u1 = int(np.clip(cu - half, 0, w - 1)), int(np.clip(cu + half, 1, w))
    v0, v1 = int(np.clip(cv - half, 0, h - 1)), int(np.clip(cv + half, 1, h))
    return np.ascontiguousarray(img[v0:v1, u0:u1]) if u1 - u0 > 8 and v1 - v0 > 8 else img


def robot_hand(img: NDArray[np.uint8], frame: RGBDFrame, chosen: ChosenGrasp) -> None:
    """The hand model's capsule axes and palm outline at the grasp, and the tcp's axes (3 cm)."""
    import cv2

    g = chosen.grasp
    shape = hand_shape(g.joints_rad)
    R, t = np.asarray(g.rotation, float), np.asarray(g.position_m, float)

    def world(p: NDArray[np.float64]) -> NDArray[np.float64]:
        out: NDArray[np.float64] = np.atleast_2d(p) @ R.T + t
        return out

    a, b = project(frame, world(shape.capsule_a_m)), project(frame, world(shape.capsule_b_m))
    for pa, pb in zip(a, b):
        if pa is not None and pb is not None:
            cv2.line(img, pa, pb, MAGENTA, 2, cv2.LINE_AA)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    corners = shape.palm_center_m + (signs * shape.palm_half_m) @ shape.palm_axes.T
    px = project(frame, world(corners))
    for i in range(8):
        for bit in (1, 2, 4):
            j = i ^ bit
            pi, pj = px[i], px[j]
            if i < j and pi is not None and pj is not None:
                cv2.line(img, pi, pj, MAGENTA, 1, cv2.LINE_AA)
    pre, tcp = project(frame, np.stack([np.asarray(chosen.pregrasp.position_m, float), t]))
    if pre is not None and tcp is not None:  # the straight approach from the pre-grasp
        cv2.line(img, pre, tcp, MAGENTA, 1, cv2.LINE_AA)
        cv2.circle(img, pre, 4, MAGENTA, 1)
    ends = project(frame, np.stack([t, *(t + 0.03 * R[:, k] for k in range(3))]))
    if ends[0] is not None:
        for end, colour in zip(ends[1:], ((255, 0, 0), (0, 200, 0), (0, 0, 255))):
            if end is not None:
                cv2.arrowedLine(img, ends[0], end, colour, 2, cv2.LINE_AA, tipLength=0.25)


__all__ = ["clouds_in", "dex_panels", "robot_hand"]
