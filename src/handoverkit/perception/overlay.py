"""Pictures of what perception found, drawn over the colour image: keypoints and skeleton, the
hand frame (x red, y green, z blue, 5 cm), the cube region, the object mask, its points and box."""
from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.perception.chain import ChainResult

BONES = [(0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10), (10, 11), (11, 12),
         (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18), (18, 19), (19, 20)]
# OrientedBox.corners_m orders corners by the sign bits (x, y, z): edges join corners one bit apart.
BOX_EDGES = [(i, i ^ b) for i in range(8) for b in (1, 2, 4) if i < i ^ b]


def _pt(p) -> tuple[int, int]:
    return int(round(float(p[0]))), int(round(float(p[1])))


def draw_overlay(frame: RGBDFrame, result: ChainResult) -> NDArray[np.uint8]:
    import cv2

    img = frame.rgb.copy()
    k = frame.intrinsics
    if result.object_mask is not None:
        tint = np.array([255, 0, 255], np.float32)
        img[result.object_mask] = (0.5 * img[result.object_mask] + 0.5 * tint).astype(np.uint8)
    if result.object_points is not None and len(result.object_points):
        px = k.project(result.object_points.points_m)
        for p in px[:: max(1, len(px) // 400)]:
            if np.all(np.isfinite(p)):
                cv2.circle(img, _pt(p), 1, (255, 255, 0), -1)
    if result.region is not None:
        r = result.region
        cv2.rectangle(img, (r.u0, r.v0), (r.u1 - 1, r.v1 - 1), (255, 255, 255), 1)
    if result.detection is not None:
        kp = result.detection.keypoints_px
        for a, b in BONES:
            cv2.line(img, _pt(kp[a]), _pt(kp[b]), (0, 255, 0), 1, cv2.LINE_AA)
        for p in kp:
            cv2.circle(img, _pt(p), 2, (255, 60, 60), -1)
    if result.hand is not None:
        T = result.hand.T_camera_hand
        o = np.asarray(T.position_m)
        for axis, colour in zip(range(3), ((255, 0, 0), (0, 255, 0), (0, 0, 255))):
            pts = k.project(np.stack([o, o + 0.05 * T.rotation[:, axis]]))
            if np.all(np.isfinite(pts)):
                cv2.arrowedLine(img, _pt(pts[0]), _pt(pts[1]), colour, 2, cv2.LINE_AA, tipLength=0.2)
    if result.box is not None:
        px = k.project(result.box.corners_m())
        if np.all(np.isfinite(px)):
            for a, b in BOX_EDGES:
                cv2.line(img, _pt(px[a]), _pt(px[b]), (255, 200, 0), 1, cv2.LINE_AA)
    failure = cast(tuple[str, str], result.failure)  # None exactly when ok
    label = "ok" if result.ok else f"{failure[0]}: {failure[1]}"
    cv2.putText(img, label[:90], (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    _legend(img)
    return img


LEGEND = (((255, 60, 60), "hand keypoints (MediaPipe)"), ((0, 255, 0), "hand skeleton"),
          ((255, 0, 0), "hand frame x"), ((0, 255, 0), "hand frame y"), ((0, 0, 255), "hand frame z (palm normal)"),
          ((255, 255, 255), "cube region"), ((255, 0, 255), "object mask"), ((255, 255, 0), "object points"),
          ((255, 200, 0), "box on the hand plane"))


def _legend(img: NDArray[np.uint8]) -> None:
    """A key to the colours, bottom left, on a dark panel."""
    import cv2

    h = img.shape[0]
    rows = len(LEGEND)
    y0 = h - 14 * rows - 8
    if y0 < 30:
        return  # too small an image for a legend
    panel = img[y0 - 4:h - 2, 4:200]
    panel[:] = (0.35 * panel).astype(np.uint8)
    for k, (colour, text) in enumerate(LEGEND):
        y = y0 + 14 * k + 8
        cv2.rectangle(img, (8, y - 6), (16, y + 2), colour, -1)
        cv2.putText(img, text, (22, y + 2), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (255, 255, 255), 1, cv2.LINE_AA)
