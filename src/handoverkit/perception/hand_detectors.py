"""MediaPipe's hand detectors as a pipeline sets them up for one episode's stream: a tracking
detector for whole frames (its palm detector runs only while no hand is followed) and a
single-image one for everything else (zoomed windows, mirrored frames, crops), built at its
first use, both closed together.

MediaPipe (perception/hands_mediapipe.py) is imported only when a detector is built.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from handoverkit.perception.hands_mediapipe import HandDetection, MediaPipeHands


class HandDetectors:
    """`tracking`: whole frames go to a tracking detector of `stream_hands` hands, built now; else
    to the single-image one. The single-image detector (`single_hands` hands) is built when first
    asked: with tracking, most episodes never need it, and building one costs 0.7 s."""

    def __init__(self, *, tracking: bool, stream_hands: int = 1, single_hands: int = 2) -> None:
        self.single_hands = single_hands
        self.single: MediaPipeHands | None = None
        self.tracker: MediaPipeHands | None = None
        if tracking:
            from handoverkit.perception.hands_mediapipe import MediaPipeHands

            self.tracker = MediaPipeHands(max_num_hands=stream_hands, static_image_mode=False)

    def detect_stream(self, rgb: NDArray[np.uint8]) -> list[HandDetection]:
        """A whole frame of the stream: the tracker's answer, or the single-image detector's."""
        return self.tracker.detect(rgb) if self.tracker is not None else self.detect_single(rgb)

    def detect_single(self, rgb: NDArray[np.uint8]) -> list[HandDetection]:
        """One image on its own (a window, a crop, a mirrored frame)."""
        if self.single is None:
            from handoverkit.perception.hands_mediapipe import MediaPipeHands

            self.single = MediaPipeHands(max_num_hands=self.single_hands)
        return self.single.detect(rgb)

    def close(self) -> None:
        """MediaPipe's graphs keep threads and ~100 MB alive until closed; an experiment runs
        hundreds of episodes in one process."""
        for name in ("single", "tracker"):
            detector = getattr(self, name)
            setattr(self, name, None)
            if detector is not None:
                detector.close()


__all__ = ["HandDetectors"]
