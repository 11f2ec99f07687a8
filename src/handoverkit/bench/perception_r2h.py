"""The robot-to-human pipeline's picture panels: the affordance map over the object crop, the
fitted source cloud with its axes in the table camera's image, and the laser scan seen from above
with the receiver and the handover location."""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.picture_marks import MAGENTA, WHITE, YELLOW, dots, project
from handoverkit.bench.visuals import titled
from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.camera import RGBDFrame
from handoverkit.pipelines.robot_to_human.perception import R2HSeen

# One colour per UMD id (0, background, is never drawn).
AFFORDANCE_RGB = np.array([(0, 0, 0), (30, 136, 229), (229, 57, 53), (67, 160, 71), (251, 192, 45),
                           (142, 36, 170), (0, 172, 193), (255, 112, 67)], np.uint8)
AFFORDANCE_COLOUR: tuple[tuple[int, int, int], ...] = tuple((int(r), int(g), int(b)) for r, g, b in AFFORDANCE_RGB)
AXIS_M = 0.06  # the drawn object axes' length
SCAN_PX, SCAN_SPAN_M = 360, 3.0  # the scan panel's side; returns farther than this from its centre are left out


def r2h_panels(seen: R2HSeen, frame: RGBDFrame) -> tuple[list[NDArray[np.uint8]], str]:
    e = seen.estimate
    names = ", ".join(UMD_AFFORDANCES[i] for i in sorted(e.labels_present))
    model = ("the fitted source cloud '" + e.source + "' (coloured by affordance) and its axes (x red, y green, z blue)"
             if seen.model_points_m is not None else "its pose from the container's geometry (axes x red, y green, z blue)")
    scan = (f"; the laser scan from above with the receiver at {np.round(seen.receiver_m, 2).tolist()} m and the "
            "handover location (found when the presentation was planned, after the pick)"
            if seen.receiver_m is not None else "; no receiver was estimated (the presentation was not planned)")
    panels = [affordance_crop(seen, frame), fitted_model(seen, frame)]
    if seen.scan is not None:
        panels.append(scan_panel(seen))
    return panels, (f"The {frame.camera_name} camera: the segmenter's affordances on the object crop ({names}), "
                    f"{model}{scan}")


def affordance_crop(seen: R2HSeen, frame: RGBDFrame) -> NDArray[np.uint8]:
    """The crop the segmenter labelled, its labels blended over the colour image, with a key."""
    import cv2

    u0, v0, u1, v1 = seen.crop_px
    rgb = frame.rgb[v0:v1, u0:u1].astype(np.float32)
    lab = np.asarray(seen.affordance_px)[v0:v1, u0:u1]
    on = lab > 0
    rgb[on] = 0.4 * rgb[on] + 0.6 * AFFORDANCE_RGB[lab[on]]
    img = rgb.astype(np.uint8)
    scale = max(1, 240 // max(1, img.shape[0]))  # a small crop is enlarged (nearest: the labels stay crisp)
    img = np.ascontiguousarray(np.repeat(np.repeat(img, scale, axis=0), scale, axis=1))
    for k, i in enumerate(sorted(int(x) for x in np.unique(lab) if x > 0)):
        y = 14 + 16 * k
        cv2.rectangle(img, (6, y - 9), (16, y + 1), AFFORDANCE_COLOUR[i], -1)
        cv2.putText(img, UMD_AFFORDANCES[i], (21, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, WHITE, 1, cv2.LINE_AA)
    return titled(img, "affordances on the crop")


def fitted_model(seen: R2HSeen, frame: RGBDFrame) -> NDArray[np.uint8]:
    """The frame with the observed points (white), the fitted source cloud by affordance and the
    fitted object frame's axes; cropped around the object with a margin."""
    import cv2

    img = frame.rgb.copy()
    e = seen.estimate
    dots(img, frame, e.points_m, WHITE, limit=600)
    if seen.model_points_m is not None:
        labels = seen.model_labels if seen.model_labels is not None else np.ones(len(seen.model_points_m), np.uint8)
        for i in np.unique(labels):
            dots(img, frame, seen.model_points_m[labels == i], AFFORDANCE_COLOUR[int(i) % 8], limit=800)
    T = e.T_world_object
    o = np.asarray(T.position_m, float)
    ends = project(frame, np.stack([o, *(o + AXIS_M * T.rotation[:, k] for k in range(3))]))
    if ends[0] is not None:
        for end, colour in zip(ends[1:], ((255, 0, 0), (0, 200, 0), (0, 0, 255))):
            if end is not None:
                cv2.arrowedLine(img, ends[0], end, colour, 2, cv2.LINE_AA, tipLength=0.2)
    u0, v0, u1, v1 = seen.crop_px
    pad = max(u1 - u0, v1 - v0) // 2
    h, w = img.shape[:2]
    crop = np.ascontiguousarray(img[max(0, v0 - pad):min(h, v1 + pad), max(0, u0 - pad):min(w, u1 + pad)])
    return titled(crop, "seen (white), fitted model and axes")


def scan_panel(seen: R2HSeen) -> NDArray[np.uint8]:
    """The scan's returns in the world's x, y seen from above, centred between the scanner and
    the receiver: the scanner, the receiver estimate and the handover location marked."""
    import cv2

    scan = seen.scan
    assert scan is not None  # the caller draws this panel only with a scan
    img = np.full((SCAN_PX, SCAN_PX, 3), 24, np.uint8)
    finite = np.isfinite(scan.ranges_m)
    a, r = np.asarray(scan.angles_rad)[finite], np.asarray(scan.ranges_m)[finite]
    local = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(r)], axis=1)
    T = scan.T_world_scanner
    world = local @ T.rotation.T + np.asarray(T.position_m, float)
    scanner = np.asarray(T.position_m, float)[:2]
    receiver = seen.receiver_m if seen.receiver_m is not None else scanner
    centre = (scanner + np.asarray(receiver, float)[:2]) / 2
    # Zoomed to the returns within SCAN_SPAN_M of the centre and the marks: a person a metre away
    # fills the panel instead of a corner of a room.
    near = world[np.linalg.norm(world[:, :2] - centre, axis=1) < SCAN_SPAN_M, :2]
    marks = [scanner, receiver] + ([] if seen.handover_location_m is None else [seen.handover_location_m[:2]])
    extent = float(np.abs(np.vstack([near, *(np.asarray(m, float)[:2] for m in marks)]) - centre).max())
    span_m = float(np.clip(3.0 * extent, 1.0, 2 * SCAN_SPAN_M))
    px_per_m = SCAN_PX / span_m

    def to_px(xy: NDArray[np.float64]) -> tuple[int, int]:  # x right, y up on the page
        d = (np.asarray(xy, float)[:2] - centre) * px_per_m
        return int(round(SCAN_PX / 2 + d[0])), int(round(SCAN_PX / 2 - d[1]))

    half = span_m / 2
    for m in range(int(np.floor(min(centre) - half)), int(np.ceil(max(centre) + half)) + 1):  # a 1 m grid
        gu, gv = to_px(np.array([m, m], float))
        cv2.line(img, (gu, 0), (gu, SCAN_PX), (55, 55, 55), 1)
        cv2.line(img, (0, gv), (SCAN_PX, gv), (55, 55, 55), 1)
    for p in world:
        cv2.circle(img, to_px(p), 1, (200, 200, 200), -1)
    cv2.drawMarker(img, to_px(scanner), (0, 200, 255), cv2.MARKER_TRIANGLE_UP, 14, 2)
    # labels on different sides of their marks (the scanner and the handover location lie close)
    for xy, colour, label, (du, dv) in ((scanner, (0, 200, 255), "scanner", (-70, 18)),
                                        (seen.receiver_m, MAGENTA, "receiver", (10, -8)),
                                        (seen.handover_location_m, YELLOW, "handover", (-40, -12))):
        if xy is not None:
            u, v = to_px(xy)
            if label != "scanner":
                cv2.circle(img, (u, v), 7, colour, 2)
            cv2.putText(img, label, (int(np.clip(u + du, 2, SCAN_PX - 72)), v + dv), cv2.FONT_HERSHEY_SIMPLEX, 0.42, colour, 1, cv2.LINE_AA)
    cv2.putText(img, f"{span_m:.1f} m across, 1 m grid, world x right, y up", (6, SCAN_PX - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.38, WHITE, 1,
                cv2.LINE_AA)
    return titled(img, f"laser scan ({int(finite.sum())} returns) from above")


__all__ = ["AFFORDANCE_RGB", "affordance_crop", "fitted_model", "r2h_panels", "scan_panel"]
