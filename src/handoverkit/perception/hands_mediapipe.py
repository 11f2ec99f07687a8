"""A thin wrapper around MediaPipe Hands (the legacy ``mediapipe.solutions.hands`` API of
mediapipe 0.10.21, with its bundled full landmark model).

MediaPipe expects RGB images; handoverkit frames are RGB already (``RGBDFrame.rgb``), so no
colour conversion happens here. Keypoints follow MediaPipe's order (wrist, thumb 1-4,
index 5-8, middle 9-12, ring 13-16, little 17-20), the same order as the simulator's ground truth.
"""
from __future__ import annotations

import os
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, SensorError

NUM_KEYPOINTS = 21
DETECTION_CONFIDENCE = 0.3
PRESENCE_CONFIDENCE = 0.3


@dataclass(frozen=True, kw_only=True)
class HandDetection:
    """One detected hand in an image."""

    keypoints_px: NDArray[np.float64]  # 21 x 2 pixel coordinates (x right, y down)
    keypoints_norm_z: NDArray[np.float64]  # (21,) MediaPipe's relative depth (wrist = 0, smaller = nearer)
    handedness: str  # "Left" or "Right" as MediaPipe reports it (it assumes a mirrored, selfie image)
    score: float  # handedness classification score in [0, 1]
    # 21 x 3 metric keypoints (MediaPipe's world landmarks): camera-aligned axes, origin at the
    # hand's approximate centre, MediaPipe's size of an average hand
    keypoints_world_m: NDArray[np.float64] | None = None


def _check_rgb(rgb: object) -> NDArray[np.uint8]:
    if not isinstance(rgb, np.ndarray):
        raise SensorError(f"MediaPipe hands needs an RGB image as a numpy array, got {type(rgb).__name__}")
    if rgb.dtype != np.uint8:
        raise SensorError(f"MediaPipe hands needs a uint8 RGB image, got dtype {rgb.dtype}")
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise SensorError(f"MediaPipe hands needs an H x W x 3 RGB image, got shape {rgb.shape}")
    if rgb.shape[0] < 16 or rgb.shape[1] < 16:
        raise SensorError(f"image {rgb.shape[1]}x{rgb.shape[0]} is too small for hand detection (at least 16x16)")
    return np.ascontiguousarray(rgb)


@contextmanager
def _quiet_native_stderr(active: bool):
    """MediaPipe's C++ graph prints informational warnings (feedback tensors, NORM_RECT) on its first
    run, which Python logging settings cannot reach; silence file descriptor 2 for that one call.
    Real failures still surface as Python exceptions."""
    if not active:
        yield
        return
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


class MediaPipeHands:
    """MediaPipe Hands on single images (``static_image_mode``: detection on every call)."""

    def __init__(self, *, max_num_hands: int = 2, model_complexity: int = 1,
                 min_detection_confidence: float = DETECTION_CONFIDENCE,
                 min_tracking_confidence: float = PRESENCE_CONFIDENCE,
                 static_image_mode: bool = True) -> None:
        """`min_detection_confidence` thresholds the palm detector's score; `min_tracking_confidence`
        thresholds the landmark model's hand-presence score, which MediaPipe applies to every
        detection, in static-image mode too. Both default to 0.3, below MediaPipe's 0.5: the
        palm detector scores the simulated hand lower than a photographed one (over the sweep of
        scripts/mediapipe_detection_rate.py, 0.5 misses about a fifth more frames), and a false
        detection is caught downstream (the hand plane needs palm keypoints on one plane with depth)."""
        for name, v in (("min_detection_confidence", min_detection_confidence),
                        ("min_tracking_confidence", min_tracking_confidence)):
            if not 0.0 <= v <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1], got {v}")
        if model_complexity not in (0, 1):
            raise ConfigError(f"model_complexity must be 0 or 1, got {model_complexity}")
        if max_num_hands < 1:
            raise ConfigError(f"max_num_hands must be at least 1, got {max_num_hands}")
        try:
            import mediapipe as mp
        except ImportError as exc:  # pragma: no cover - mediapipe is a core dependency
            raise SensorError(f"mediapipe is not installed: {exc}") from None
        # The graph loads its models on threads of its own right after construction, and TensorFlow
        # Lite and absl announce that on stderr: stay quiet until one (blank) image has gone through,
        # which waits for the graph to be up.
        with _quiet_native_stderr(True):
            self._hands = mp.solutions.hands.Hands(static_image_mode=static_image_mode, max_num_hands=max_num_hands,
                                                   model_complexity=model_complexity,
                                                   min_detection_confidence=min_detection_confidence,
                                                   min_tracking_confidence=min_tracking_confidence)
            self._hands.process(np.zeros((64, 64, 3), dtype=np.uint8))

    # The landmark model starts (and warns) only on the first image with a palm in it: stay quiet
    # until a call has run both models.
    _first_call = True

    def detect(self, rgb: NDArray[np.uint8]) -> list[HandDetection]:
        """Hands in an H x W x 3 uint8 RGB image; an empty list if there are none."""
        if self._hands is None:
            raise SensorError("MediaPipeHands is closed")
        img = _check_rgb(rgb)
        h, w = img.shape[:2]
        with _quiet_native_stderr(self._first_call):
            result = self._hands.process(img)
        if not result.multi_hand_landmarks:
            return []
        self._first_call = False
        out = []
        worlds = result.multi_hand_world_landmarks or [None] * len(result.multi_hand_landmarks)
        for landmarks, handed, world in zip(result.multi_hand_landmarks, result.multi_handedness, worlds):
            lm = np.array([(p.x, p.y, p.z) for p in landmarks.landmark], dtype=np.float64)
            cls = handed.classification[0]
            wm = None if world is None else np.array([(p.x, p.y, p.z) for p in world.landmark], dtype=np.float64)
            out.append(HandDetection(keypoints_px=lm[:, :2] * np.array([w, h], dtype=np.float64),
                                     keypoints_norm_z=lm[:, 2].copy(), handedness=cls.label,
                                     score=float(cls.score), keypoints_world_m=wm))
        return out

    def close(self) -> None:
        if self._hands is not None:
            self._hands.close()
            self._hands = None

    def __enter__(self) -> MediaPipeHands:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["HandDetection", "MediaPipeHands", "NUM_KEYPOINTS"]
