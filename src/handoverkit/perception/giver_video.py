"""A person's offer, recovered from a video of their hand: the hand's path in 3D, smoothed, and
when the offer's approach and hold began (`handoverkit giver from-video`).

MediaPipe gives, per frame, the hand's 21 landmarks in the image and in metres about the hand's own
centre (camera-aligned axes). With the camera's intrinsics the hand's centre in the camera frame is
the translation that projects the metric landmarks onto the image ones (linear least squares: the
pinhole equations are linear in it). MediaPipe's metric landmarks are those of an average adult
hand, which fixes the depth scale; a person's measured hand length (`hand_length_m`, wrist to middle
knuckle) rescales them. The motion is in metres, and the simulated giver's adult-sized hand makes it
as recorded.

The camera faces the person from the receiver's side, level or looking down by a known pitch
(`camera_pitch_deg`), as a webcam on the robot's side of the table would: once levelled, the
camera's -z is the giver's forward (towards the receiver), its x the giver's left (the mirror image
of a selfie preview: `mirrored` if the video is one), its -y up.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.perception.hands_mediapipe import HandDetection, MediaPipeHands

WRIST, MIDDLE_MCP = 0, 9


@dataclass(frozen=True, kw_only=True)
class GiverVideoConfig:
    # The person's wrist-to-middle-knuckle length, if measured: MediaPipe's metric landmarks are an
    # average adult hand's, so without it depth is that of an average hand seen the same size.
    hand_length_m: float | None = None
    hfov_deg: float = 60.0  # the camera's horizontal field of view, when no intrinsics are given
    mirrored: bool = False  # the video is a mirror image (a selfie preview)
    camera_pitch_deg: float = 0.0  # the camera looks this far down from level (a webcam above the hand)
    smoothing_s: float = 0.25  # Savitzky-Golay window over the hand's path
    still_speed_mps: float = 0.06  # slower than this, the hand holds still
    still_for_s: float = 0.4  # a hold lasts at least this long
    max_gap_s: float = 0.5  # frames without a hand shorter than this are interpolated
    lead_in_s: float = 0.5  # kept before the approach starts
    max_travel_m: float = 0.25  # the path starts where the hand is this close to its hold, at most

    def __post_init__(self) -> None:
        if self.hand_length_m is not None and not (math.isfinite(self.hand_length_m) and 0.03 <= self.hand_length_m <= 0.2):
            raise ConfigError(f"hand_length_m (wrist to middle knuckle) must be 0.03-0.2 m, got {self.hand_length_m!r}")
        for name in ("smoothing_s", "still_speed_mps", "still_for_s", "max_gap_s", "max_travel_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be a positive number, got {v!r}")
        if not 20.0 <= self.hfov_deg <= 150.0:
            raise ConfigError(f"hfov_deg must be in [20, 150] degrees, got {self.hfov_deg}")
        if not -80.0 <= self.camera_pitch_deg <= 80.0:
            raise ConfigError(f"camera_pitch_deg must be in [-80, 80] degrees, got {self.camera_pitch_deg}")
        if not 0.0 <= self.lead_in_s <= 5.0:
            raise ConfigError(f"lead_in_s must be in [0, 5] s, got {self.lead_in_s}")


@dataclass(frozen=True, kw_only=True)
class HandPath:
    """The hand's centre per frame in the camera frame (NaN where no hand was found)."""

    times_s: NDArray[np.float64]
    centres_camera_m: NDArray[np.float64]  # N x 3
    hand_scale: float  # the factor MediaPipe's metric landmarks were scaled by (the hand's measured size / theirs)


@dataclass(frozen=True, kw_only=True)
class GiverVideoResult:
    motion: GiverMotion
    frames: int
    frames_with_hand: int
    fps: float
    hand_scale: float
    path_giver_m: NDArray[np.float64]  # the whole smoothed path (forward, left, up) from the hold, for the picture
    path_times_s: NDArray[np.float64]  # its times, on the video's clock
    clip_start_s: float  # where on the video's clock the motion's 0 s lies
    approach_m: float  # how far the hand travelled from the motion's start to the hold


def intrinsics_from_fov(width_px: int, height_px: int, hfov_deg: float) -> CameraIntrinsics:
    f = 0.5 * width_px / math.tan(math.radians(hfov_deg) / 2)
    return CameraIntrinsics(width_px=width_px, height_px=height_px, fx_px=f, fy_px=f, cx_px=width_px / 2,
                            cy_px=height_px / 2)


def hand_centre_in_camera(detection: HandDetection, intrinsics: CameraIntrinsics, scale: float) -> NDArray[np.float64]:
    """The translation t that puts the hand's (scaled) metric landmarks where the image shows them:
    u = fx (X + tx) / (Z + tz) + cx is linear in t, so one least-squares solve over 21 points."""
    if detection.keypoints_world_m is None:
        raise PerceptionError("the hand detection has no metric (world) landmarks")
    W = scale * detection.keypoints_world_m
    du = detection.keypoints_px[:, 0] - intrinsics.cx_px
    dv = detection.keypoints_px[:, 1] - intrinsics.cy_px
    n = len(W)
    A = np.zeros((2 * n, 3))
    b = np.zeros(2 * n)
    A[:n, 0], A[:n, 2], b[:n] = intrinsics.fx_px, -du, du * W[:, 2] - intrinsics.fx_px * W[:, 0]
    A[n:, 1], A[n:, 2], b[n:] = intrinsics.fy_px, -dv, dv * W[:, 2] - intrinsics.fy_px * W[:, 1]
    t, *_ = np.linalg.lstsq(A, b, rcond=None)
    return t


def _pick(hands: list[HandDetection], previous_px: NDArray | None) -> HandDetection | None:
    hands = [h for h in hands if h.keypoints_world_m is not None]
    if not hands:
        return None
    if previous_px is not None:  # the same hand as before: the one whose centre moved least
        return min(hands, key=lambda h: float(np.linalg.norm(h.keypoints_px.mean(axis=0) - previous_px)))
    return max(hands, key=lambda h: float(np.ptp(h.keypoints_px, axis=0).prod()))  # else the largest in view


def track_hand(frames: Iterable[NDArray[np.uint8]], fps: float, config: GiverVideoConfig,
               intrinsics: CameraIntrinsics | None = None, hands: MediaPipeHands | None = None,
               progress=None) -> HandPath:
    """MediaPipe on every frame, the hand's centre per frame in the camera frame."""
    if not (math.isfinite(fps) and fps > 0):
        raise ConfigError(f"the video's frame rate must be positive, got {fps}")
    own = hands is None
    # detection on every frame: MediaPipe's tracking mode loses a hand that turns while it reaches
    hands = hands or MediaPipeHands(max_num_hands=2, static_image_mode=True)
    picked: list[HandDetection | None] = []
    K = intrinsics
    previous: NDArray | None = None
    try:
        for rgb in frames:
            if K is None:
                K = intrinsics_from_fov(rgb.shape[1], rgb.shape[0], config.hfov_deg)
            elif (rgb.shape[1], rgb.shape[0]) != (K.width_px, K.height_px):
                raise ConfigError(f"the video's frames are {rgb.shape[1]}x{rgb.shape[0]}, the intrinsics are for "
                                  f"{K.width_px}x{K.height_px}")
            det = _pick(hands.detect(rgb), previous)
            previous = None if det is None else det.keypoints_px.mean(axis=0)
            picked.append(det)
            if progress is not None:
                progress(1)
    finally:
        if own:
            hands.close()
    if K is None or not picked:
        raise PerceptionError("the video has no frames")
    found = [d for d in picked if d is not None]
    if not found:
        raise PerceptionError(f"no hand found in any of the video's {len(picked)} frames")
    scale = 1.0
    if config.hand_length_m is not None:
        lengths = [float(np.linalg.norm(d.keypoints_world_m[MIDDLE_MCP] - d.keypoints_world_m[WRIST]))  # type: ignore[index]
                   for d in found]
        scale = config.hand_length_m / float(np.median(lengths))
    centres = np.full((len(picked), 3), np.nan)
    for i, d in enumerate(picked):
        if d is not None:
            c = hand_centre_in_camera(d, K, scale)
            if c[2] > 0.05:  # a hand behind the camera is a failed solve
                centres[i] = c
    return HandPath(times_s=np.arange(len(picked)) / fps, centres_camera_m=centres, hand_scale=scale)


def _longest_covered_run(valid: NDArray[np.bool_], max_gap: int) -> tuple[int, int]:
    """First and last index of the longest stretch whose gaps without a hand are at most `max_gap` frames."""
    idx = np.flatnonzero(valid)
    stretches, start = [], int(idx[0])
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a - 1 > max_gap:
            stretches.append((start, int(a)))
            start = int(b)
    stretches.append((start, int(idx[-1])))
    return max(stretches, key=lambda ab: ab[1] - ab[0])


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def motion_from_path(path: HandPath, config: GiverVideoConfig, source: str = "") -> GiverVideoResult:
    """The offer in a hand's path: smoothed, in the giver's frame, from shortly before the approach
    to the end of the hold, relative to the hold's position."""
    from scipy.signal import savgol_filter

    t, c = path.times_s, path.centres_camera_m
    n = len(t)
    dt = float(t[1] - t[0]) if n > 1 else 1.0
    valid = np.all(np.isfinite(c), axis=1)
    if valid.sum() < 3:
        raise PerceptionError(f"a hand was found in {int(valid.sum())} of {n} frames: too few for a motion")
    first, last = _longest_covered_run(valid, max(1, round(config.max_gap_s / dt)))
    if (last - first) * dt < config.still_for_s:
        raise PerceptionError(f"the longest stretch with the hand in view lasts {(last - first) * dt:.2f} s; a motion "
                              f"needs a hold of {config.still_for_s} s in view (gaps up to {config.max_gap_s} s)")
    tt, cc, ok = t[first:last + 1], c[first:last + 1], valid[first:last + 1]
    cc = np.column_stack([np.interp(tt, tt[ok], cc[ok, k]) for k in range(3)])
    # camera (x right, y down, z away) levelled (turned up about its x axis by its pitch), then to the
    # giver's frame (forward to the camera, left, up)
    pitch = math.radians(config.camera_pitch_deg)
    y_level = cc[:, 1] * math.cos(pitch) + cc[:, 2] * math.sin(pitch)
    z_level = -cc[:, 1] * math.sin(pitch) + cc[:, 2] * math.cos(pitch)
    giver = np.column_stack([-z_level, cc[:, 0] * (-1.0 if config.mirrored else 1.0), -y_level])
    def smooth(path: NDArray[np.float64], seconds: float) -> NDArray[np.float64]:
        window = max(5, int(round(seconds / dt)) | 1)
        return savgol_filter(path, window, 2, axis=0) if window <= len(path) else path

    # The phases are read off a speed smoothed over twice the window: depth from one camera jitters
    # by centimetres from frame to frame, which reads as speed in a hand that holds still.
    speed = np.linalg.norm(np.gradient(smooth(giver, 2 * config.smoothing_s), dt, axis=0), axis=1)
    giver = smooth(giver, config.smoothing_s)
    still = speed < config.still_speed_mps
    holds = [(a, b) for a, b in _runs(still) if (b - a) * dt >= config.still_for_s]
    if not holds:
        raise PerceptionError(f"the hand never holds still for {config.still_for_s} s (slower than "
                              f"{config.still_speed_mps} m/s; its slowest {speed.min():.2f} m/s) while in view "
                              f"({tt[0]:.2f}-{tt[-1]:.2f} s of {t[-1]:.2f} s, a hand in {int(valid.sum())} of {n} "
                              "frames): no offer to hold")
    # the offer is the hold nearest the receiver (the hand reaches out, then waits)
    h0, h1 = max(holds, key=lambda ab: float(np.median(giver[ab[0]:ab[1] + 1, 0])))
    hold_m = np.median(giver[h0:h1 + 1], axis=0)
    offsets = giver - hold_m
    # the approach starts where the hand last rested before the hold (a pause of a fifth of a
    # second; a slower moment while reaching is not one), else where the recording starts
    rests = [b for a, b in _runs(still[:h0]) if (b - a) * dt >= 0.2]
    approach = int(rests[-1]) + 1 if rests else 0
    start = max(0, approach - int(round(config.lead_in_s / dt)))
    far = np.flatnonzero(np.linalg.norm(offsets[:h0 + 1], axis=1) > config.max_travel_m)
    start = max(start, int(far[-1]) + 1 if far.size else 0)
    approach = max(approach, start)
    clip = offsets[start:h1 + 1]
    times = tt[start:h1 + 1] - tt[start]
    motion = GiverMotion(times_s=tuple(times), offsets_m=tuple(map(tuple, clip)),
                         approach_start_s=float(tt[approach] - tt[start]), hold_start_s=float(tt[h0] - tt[start]),
                         source=source)
    return GiverVideoResult(motion=motion, frames=n, frames_with_hand=int(valid.sum()), fps=1.0 / dt,
                            hand_scale=path.hand_scale, path_giver_m=offsets, path_times_s=tt,
                            clip_start_s=float(tt[start]), approach_m=float(np.linalg.norm(clip[0])))


__all__ = ["GiverVideoConfig", "GiverVideoResult", "HandPath", "hand_centre_in_camera", "intrinsics_from_fov",
           "motion_from_path", "track_hand"]
