"""Small drawing helpers of the perception pictures: world points into a frame's image, jaw
lines, and panels of one height in rows."""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.visuals import side_by_side
from handoverkit.core.camera import RGBDFrame, project_world_points

PANEL_H_PX = 360  # every panel is scaled to this height before they are put side by side
WHITE, YELLOW, MAGENTA, CYAN, ORANGE = (255, 255, 255), (255, 220, 0), (255, 0, 255), (0, 230, 255), (255, 140, 40)


def project(frame: RGBDFrame, points_m: NDArray[np.float64]) -> list[tuple[int, int] | None]:
    """Pixels of world points (None behind the camera or far outside the image)."""
    px = project_world_points(frame.intrinsics, frame.T_world_camera, points_m)
    w, h = frame.intrinsics.width_px, frame.intrinsics.height_px
    return [(int(round(float(u))), int(round(float(v)))) if np.isfinite(u) and np.isfinite(v) and -w < u < 2 * w
            and -h < v < 2 * h else None for u, v in px]


def dots(img: NDArray[np.uint8], frame: RGBDFrame, points_m: NDArray[np.float64], colour: tuple[int, int, int],
         limit: int = 1500) -> None:
    """World points as dots (at most `limit`, evenly strided)."""
    import cv2

    pts = np.asarray(points_m, float).reshape(-1, 3)
    for p in project(frame, pts[:: max(1, len(pts) // limit)]):
        if p is not None:
            cv2.circle(img, p, 1, colour, -1)


def jaw_line(img: NDArray[np.uint8], pixel: tuple[int, int], theta_deg: float, half_px: int = 22) -> None:
    """The jaws' closing direction through `pixel`, theta counter-clockwise from +u (v points down)."""
    import cv2

    du, dv = half_px * math.cos(math.radians(theta_deg)), -half_px * math.sin(math.radians(theta_deg))
    u, v = pixel
    a, b = (int(round(u - du)), int(round(v - dv))), (int(round(u + du)), int(round(v + dv)))
    cv2.line(img, a, b, (0, 0, 0), 4, cv2.LINE_AA)
    cv2.line(img, a, b, WHITE, 2, cv2.LINE_AA)
    for end in (a, b):
        cv2.circle(img, end, 4, WHITE, -1)
    cv2.circle(img, pixel, 3, MAGENTA, -1)


def fit_height(img: NDArray[np.uint8], height_px: int = PANEL_H_PX) -> NDArray[np.uint8]:
    import cv2

    scale = height_px / img.shape[0]
    out = cv2.resize(img, (max(1, round(img.shape[1] * scale)), height_px),
                     interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    return np.asarray(out, np.uint8)


def row(panels: list[NDArray[np.uint8]], height_px: int = PANEL_H_PX) -> NDArray[np.uint8]:
    """The panels at one height, side by side with a thin gap; at most three a row, rows stacked."""
    if not panels:
        return np.zeros((height_px, height_px, 3), np.uint8)
    gap = np.full((height_px, 6, 3), 40, np.uint8)
    rows = []
    for i in range(0, len(panels), 3):
        parts: list[NDArray[np.uint8]] = []
        for p in panels[i:i + 3]:
            parts += [fit_height(p, height_px), gap]
        rows.append(side_by_side(*parts[:-1]))
    width = max(r.shape[1] for r in rows)
    return np.concatenate([np.pad(r, ((0, 6), (0, width - r.shape[1]), (0, 0))) for r in rows], axis=0)


__all__ = ["CYAN", "MAGENTA", "ORANGE", "PANEL_H_PX", "WHITE", "YELLOW", "dots", "fit_height", "jaw_line", "project", "row"]
