"""Finding the giving hand in a camera stream, not in one image: zoomed windows and a short memory.

MediaPipe's palm detector sees the whole image letterboxed to 192 x 192 pixels. A hand that fills
a fifth of a VGA frame and carries an object over its palm (a banana, a plush toy) is then often
missed, although the same detector finds it at once in a crop where the hand is twice as large
(measured on the Kinect v1 frames of Experiment 1: see docs/soft_handover.md). A camera stream
also offers what a single image does not: where the hand was a moment ago, and that a giver
holds the hand still while offering.

`HandSearch.detect` therefore tries, in order, stopping at the first hit:
  1. the whole image (MediaPipe as it is);
  2. a square window around the last detection (the hand is still where it was);
  3. overlapping square windows tiling the image at several sizes, each upscaled by MediaPipe's
     own letterbox, and the image mirrored (the palm detector is not mirror-symmetric): at most
     `budget` of them per frame, taken in turn across frames, so that a frame without a hand
     costs a bounded time and a few frames cover every window;
and when all of them miss, it returns the last detection again, for at most `carry_frames`
frames in a row, marked `carried` (a hand held still for a quarter of a second does not vanish
because one frame was hard). Keypoints found in a window are mapped back to full-image pixels.

The whole image and the windows may go to different detectors: the whole frames of a stream to
MediaPipe in its tracking mode (which skips the palm detector while it follows a hand: 12 against
25 ms per frame here), the windows and the mirrored image to a single-image detector, because a
tracker fed crops of changing places would follow the wrong thing.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.perception.hands_mediapipe import HandDetection

Detect = Callable[[NDArray[np.uint8]], list[HandDetection]]


@dataclass(frozen=True, kw_only=True)
class HandSearchConfig:
    """`window_px`: sides of the tiling windows (half-overlapping); () turns the windows off.
    `mirror`: also try the mirrored image. `budget`: windows tried per frame.
    `track_margin`: the window around the last hit is the keypoints' bounding box grown by this
    factor on each side. `carry_frames`: frames the last detection stands in for a miss; 0 off."""

    window_px: tuple[int, ...] = (320, 240, 200)
    mirror: bool = True
    budget: int = 8
    track_margin: float = 0.8
    carry_frames: int = 5

    def __post_init__(self) -> None:
        if any(not isinstance(v, int) or v < 64 for v in self.window_px):
            raise ConfigError(f"window_px must be window sides of at least 64 pixels, got {self.window_px}")
        if not 1 <= self.budget <= 200:
            raise ConfigError(f"budget must be in [1, 200], got {self.budget}")
        if not 0.0 <= self.track_margin <= 5.0:
            raise ConfigError(f"track_margin must be in [0, 5], got {self.track_margin}")
        if not 0 <= self.carry_frames <= 100:
            raise ConfigError(f"carry_frames must be in [0, 100], got {self.carry_frames}")


def from_crop(d: HandDetection, x0: int, y0: int = 0) -> HandDetection:
    """A detection made in the crop whose top-left corner is pixel (x0, y0), in the full image."""
    return replace(d, keypoints_px=np.asarray(d.keypoints_px, dtype=np.float64) + np.array([x0, y0], dtype=np.float64))


def tiles(height: int, width: int, side: int) -> Iterator[tuple[int, int, int]]:
    """(x0, y0, side) of half-overlapping square windows covering the image, centre ones first
    (the hand offered to a camera is rarely at its border)."""
    side = min(side, height, width)
    stride = max(1, side // 2)
    xs = sorted(set(list(range(0, width - side + 1, stride)) + [width - side]))
    ys = sorted(set(list(range(0, height - side + 1, stride)) + [height - side]))
    cx, cy = width / 2, height / 2
    for x, y in sorted(((x, y) for x in xs for y in ys),
                       key=lambda p: (p[0] + side / 2 - cx) ** 2 + (p[1] + side / 2 - cy) ** 2):
        yield x, y, side


class HandSearch:
    """A hand detector for a stream of frames from one camera (see the module docstring).
    `detect` has MediaPipeHands.detect's signature, so it drops into the perception chain."""

    def __init__(self, detect: Detect, config: HandSearchConfig = HandSearchConfig(), *,
                 window_detect: Detect | None = None) -> None:
        """`detect` runs on every whole frame; `window_detect` (default `detect`) on the windows and
        the mirrored image."""
        self._detect_full = detect
        self._detect = window_detect if window_detect is not None else detect
        self.config = config
        self.last: HandDetection | None = None
        self.carried = 0
        self.source = "none"  # how the last call found its hand: full, track, tile, mirror, carried, none
        self._cursor = 0  # the next window to try, across frames
        self._hit: int | None = None  # the candidate that gave the last hit

    def reset(self) -> None:
        self.last, self.carried, self.source, self._cursor, self._hit = None, 0, "none", 0, None

    def reject(self) -> None:
        """The caller found the last hand implausible (no object on it, say): forget it, and go on
        searching from the window after the one that gave it. A hand seen in the whole image is
        kept (it is the detector's best guess, not one of ours)."""
        if self.source in ("track", "tile", "mirror", "carried"):
            self.last, self.carried = None, 0
            if self._hit is not None:
                self._cursor = self._hit + 1

    def _candidates(self, h: int, w: int) -> list[tuple[int, int, int] | None]:
        """The windows of every size, the mirrored image (None) after the largest ones."""
        out: list[tuple[int, int, int] | None] = []
        for k, side in enumerate(self.config.window_px):
            out.extend(tiles(h, w, side))
            if k == 0 and self.config.mirror:
                out.append(None)
        if not self.config.window_px and self.config.mirror:
            out.append(None)
        return out

    def _mirrored(self, rgb: NDArray[np.uint8]) -> list[HandDetection]:
        w = rgb.shape[1]
        flip = {"Left": "Right", "Right": "Left"}
        return [replace(d, keypoints_px=np.column_stack([w - 1 - d.keypoints_px[:, 0], d.keypoints_px[:, 1]]),
                        handedness=flip.get(d.handedness, d.handedness))
                for d in self._detect(np.ascontiguousarray(rgb[:, ::-1]))]

    def _in_window(self, rgb: NDArray[np.uint8], x0: int, y0: int, side_w: int, side_h: int) -> list[HandDetection]:
        crop = np.ascontiguousarray(rgb[y0:y0 + side_h, x0:x0 + side_w])
        if crop.shape[0] < 16 or crop.shape[1] < 16:
            return []
        return [from_crop(d, x0, y0) for d in self._detect(crop)]

    def _track_window(self, h: int, w: int) -> tuple[int, int, int, int] | None:
        if self.last is None:
            return None
        kp = self.last.keypoints_px
        lo, hi = kp.min(axis=0), kp.max(axis=0)
        side = float(max(hi - lo)) * (1 + 2 * self.config.track_margin)
        c = (lo + hi) / 2
        x0, y0 = int(max(0, c[0] - side / 2)), int(max(0, c[1] - side / 2))
        x1, y1 = int(min(w, c[0] + side / 2)), int(min(h, c[1] + side / 2))
        return (x0, y0, x1 - x0, y1 - y0) if x1 - x0 >= 16 and y1 - y0 >= 16 else None

    def detect(self, rgb: NDArray[np.uint8]) -> list[HandDetection]:
        h, w = rgb.shape[:2]
        found, source = self._detect_full(rgb), "full"
        if not found:
            win = self._track_window(h, w)
            if win is not None and (win[2] < w or win[3] < h):
                found, source = self._in_window(rgb, *win), "track"
        candidates = self._candidates(h, w) if not found else []
        for _ in range(min(self.config.budget, len(candidates))):
            c = candidates[self._cursor % len(candidates)]
            self._cursor += 1
            found, source = (self._mirrored(rgb), "mirror") if c is None else (self._in_window(rgb, c[0], c[1], c[2], c[2]), "tile")
            if found:
                self._hit = self._cursor - 1
                self._cursor = 0  # a hand lost again later is looked for in the likeliest windows first
                break
        if found:
            self.last, self.carried, self.source = max(found, key=lambda d: d.score), 0, source
            return found
        if self.last is not None and self.carried < self.config.carry_frames:
            self.carried += 1
            self.source = "carried"
            return [self.last]
        self.last, self.source = None, "none"
        return []


__all__ = ["HandSearch", "HandSearchConfig", "from_crop", "tiles"]
